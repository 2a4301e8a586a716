// A settings file (experiment/detector_settings.h): each method's settings written as a
// search chose them read back as the same options, and a bad file refused in one line naming
// the file, the entry and the field.
#include "experiment/detector_settings.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/subprocess.h"
#include "util/error.h"

using namespace updraft;
using namespace updraft::experiment;
using ::testing::HasSubstr;

namespace {

std::string settings_refusal(const std::string& text) {
  try {
    parse_detector_settings(text, "s.textproto");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

detection::DetectorOptions options_of(detection::Method m) {
  detection::DetectorOptions o;
  o.method = m;
  if (m == detection::Method::kLearned) {
    o.model.emplace();
    o.model->detector.emplace();
  }
  return o;
}

}  // namespace

TEST(DetectorSettings, EachMethodsSettingsWrittenReadBackAsTheSameOptions) {
  // GIVEN settings a search could choose, one of each kind, none of them the defaults
  auto netto = options_of(detection::Method::kNetto);
  netto.netto.threshold_m_s = netto.locator.netto.threshold_m_s = 0.9;
  netto.netto.off_m_s = netto.locator.netto.off_m_s = 0.5;
  netto.confirm_s = 2.0;
  auto ekf = options_of(detection::Method::kEkf);
  ekf.ekf.trigger_m_s = 1.3;
  ekf.ekf.mccready_m_s = -0.6;
  auto locator = options_of(detection::Method::kLocator);
  locator.netto.threshold_m_s = locator.locator.netto.threshold_m_s = 1.1;
  locator.netto.off_m_s = locator.locator.netto.off_m_s = 0.3;
  auto learned = options_of(detection::Method::kLearned);
  learned.model->model_id = "m-0123456789abcdef";
  learned.model->detector->rising_on = -0.6;
  learned.model->detector->rising_off = -0.95;
  learned.confirm_s = 5.0;
  config::DetectorSettings file;
  file.set_chosen_on("a test");
  for (const auto* o : {&netto, &ekf, &locator, &learned}) *file.add_method() = settings_of(*o, "as chosen");
  // WHEN they are written and read back
  updraft::test::TempDir tmp;
  const std::string path = tmp.path() + "/settings.textproto";
  write_detector_settings(path, file);
  const auto read = load_detector_settings(path);
  EXPECT_EQ(read.chosen_on, "a test");
  ASSERT_EQ(read.methods.size(), 4u);
  EXPECT_EQ(read.method_names(), "netto, ekf, locator, learned");
  // THEN each applied to a method's defaults gives the options chosen
  auto n = options_of(detection::Method::kNetto);
  EXPECT_TRUE(apply_settings(read, n));
  EXPECT_EQ(n.netto.threshold_m_s, 0.9);
  EXPECT_EQ(n.netto.off_m_s, 0.5);
  EXPECT_EQ(n.locator.netto.threshold_m_s, 0.9);
  EXPECT_EQ(n.confirm_s, 2.0);
  auto loc = options_of(detection::Method::kLocator);
  EXPECT_TRUE(apply_settings(read, loc));
  EXPECT_EQ(loc.locator.netto.threshold_m_s, 1.1);
  EXPECT_EQ(loc.locator.netto.off_m_s, 0.3);
  auto e = options_of(detection::Method::kEkf);
  EXPECT_TRUE(apply_settings(read, e));
  EXPECT_EQ(e.ekf.trigger_m_s, 1.3);
  EXPECT_EQ(e.ekf.mccready_m_s, -0.6);
  EXPECT_EQ(e.confirm_s, 0.0);
  auto l = options_of(detection::Method::kLearned);
  l.model->model_id = "m-0123456789abcdef";
  EXPECT_TRUE(apply_settings(read, l));
  EXPECT_EQ(l.model->detector->rising_on, -0.6);
  EXPECT_EQ(l.model->detector->rising_off, -0.95);
  EXPECT_EQ(l.confirm_s, 5.0);
  EXPECT_EQ(read.find(detection::Method::kLearned)->setting(), "as chosen");
  EXPECT_EQ(read.find(detection::Method::kLearned)->model_id(), "m-0123456789abcdef");
  // and a method the file does not name keeps its defaults
  auto neuron = options_of(detection::Method::kNeuron);
  EXPECT_FALSE(apply_settings(read, neuron));
  EXPECT_EQ(neuron.confirm_s, 0.0);
  // and the learned method's settings need its model, the one they were chosen for
  detection::DetectorOptions bare;
  bare.method = detection::Method::kLearned;
  EXPECT_THROW(apply_settings(read, bare), InputError);
  auto other = options_of(detection::Method::kLearned);
  other.model->model_id = "m-fedcba9876543210";
  try {
    apply_settings(read, other);
    ADD_FAILURE() << "another model's settings applied";
  } catch (const InputError& err) {
    EXPECT_THAT(err.what(), HasSubstr(path + ": method[3] (learned): chosen for model m-0123456789abcdef, not this one "
                                      "(m-fedcba9876543210)"));
  }
  EXPECT_EQ(other.model->detector->rising_on, 0.5);  // untouched
}

TEST(DetectorSettings, ABadFileIsOneLineNamingTheFileTheEntryAndTheField) {
  EXPECT_THAT(settings_refusal(""), HasSubstr("s.textproto: method: missing"));
  EXPECT_THAT(settings_refusal("method { method: \"nettto\" }"),
              HasSubstr("s.textproto: method[0].method: 'nettto' is unknown; allowed: "));
  EXPECT_THAT(settings_refusal("method { threshold_m_s: 1 }"), HasSubstr("method[0].method: missing"));
  EXPECT_THAT(settings_refusal("method { method: \"ekf\" threshold_m_s: 1 }"),
              HasSubstr("method[0].threshold_m_s: not a setting of ekf; its settings: trigger_m_s, mccready_m_s, confirm_s"));
  EXPECT_THAT(settings_refusal("method { method: \"netto\" rising_on: 0.5 }"), HasSubstr("method[0].rising_on: not a setting of netto"));
  EXPECT_THAT(settings_refusal("method { method: \"neuron\" trigger_m_s: 0.5 }"),
              HasSubstr("method[0].trigger_m_s: not a setting of neuron; its settings: confirm_s"));
  EXPECT_THAT(settings_refusal("method { method: \"netto\" threshold_m_s: 11 }"),
              HasSubstr("method[0].threshold_m_s: 11 is out of range; allowed -5 ... 10 m/s"));
  EXPECT_THAT(settings_refusal("method { method: \"netto\" threshold_m_s: nan }"), HasSubstr("method[0].threshold_m_s: nan is out of range"));
  EXPECT_THAT(settings_refusal("method { method: \"netto\" threshold_m_s: 0.5 off_m_s: 0.7 }"),
              HasSubstr("method[0].off_m_s: 0.7 is out of range; allowed -10 ... 0.5 m/s (at most its threshold_m_s)"));
  EXPECT_THAT(settings_refusal("method { method: \"learned\" rising_on: 1.5 }"), HasSubstr("method[0].rising_on: 1.5 is out of range; allowed -1 ... 1"));
  EXPECT_THAT(settings_refusal("method { method: \"learned\" rising_on: 0.2 rising_off: 0.3 }"),
              HasSubstr("method[0].rising_off: 0.3 is out of range; allowed -1 ... 0.2 (at most its rising_on)"));
  EXPECT_THAT(settings_refusal("method { method: \"ekf\" confirm_s: -1 }"), HasSubstr("method[0].confirm_s: -1 is out of range; allowed 0 ... 600 s"));
  EXPECT_THAT(settings_refusal("method { method: \"ekf\" confirm_s: inf }"), HasSubstr("method[0].confirm_s: inf is out of range"));
  EXPECT_THAT(settings_refusal("method { method: \"ekf\" }\nmethod { method: \"ekf\" }"), HasSubstr("method[1].method: 'ekf' is given twice"));
  EXPECT_THAT(settings_refusal("method { method: \"ekf\" }\nmethod { colour: 1 }"), HasSubstr("s.textproto:2:"));
  for (const auto& text : {std::string(""), std::string("method { method: \"netto\" threshold_m_s: 11 }")})
    EXPECT_EQ(settings_refusal(text).find('\n'), std::string::npos);
  EXPECT_THAT(settings_refusal("method { method: \"netto\" model_id: \"m-1\" }"), HasSubstr("method[0].model_id: not a setting of netto"));
  // An off above the on it ends up with (only one of them given) is refused when applied,
  // naming the file and the entry.
  const auto refused_on_apply = [](const std::string& text, detection::DetectorOptions o) {
    try {
      apply_settings(parse_detector_settings(text, "s.textproto"), o);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto learned = options_of(detection::Method::kLearned);
  learned.model->detector->rising_off = 0.3;
  EXPECT_THAT(refused_on_apply("method { method: \"learned\" rising_on: 0.1 }", learned),
              HasSubstr("s.textproto: method[0] (learned): rising_off 0.3 is above the rising_on 0.1"));
  EXPECT_THAT(refused_on_apply("method { method: \"ekf\" }\nmethod { method: \"netto\" off_m_s: 0.9 }",
                               options_of(detection::Method::kNetto)),
              HasSubstr("s.textproto: method[1] (netto): off_m_s 0.9 is above the threshold_m_s 0.5"));
}
