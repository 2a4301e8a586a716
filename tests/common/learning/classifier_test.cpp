#include "learning/classifier.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "model.pb.h"
#include "support/subprocess.h"
#include "util/error.h"

using namespace updraft;
using namespace updraft::learning;
using ::testing::HasSubstr;

namespace {

Model sample_model() {
  Model m;
  m.classifier.spec = {{Feature::kVerticalSpeed, Feature::kFlightPathAngle}, 2};
  m.classifier.scaling.mean = Eigen::Vector4d(1, 2, 3, 4);
  m.classifier.scaling.scale = Eigen::Vector4d(0.5, 1, 1, 2);
  m.classifier.neuron = TanhNeuron(Eigen::Vector4d(0.1, -0.2, 0.3, -0.4), 0.05);
  m.provenance = {"unit", 99, 1.5, 7, "test"};
  return m;
}

std::string load_error(const std::string& path) {
  try {
    load_checkpoint(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

void rewrite(const std::string& path, const std::function<void(model::Checkpoint&)>& edit) {
  model::Checkpoint c;
  {
    std::ifstream in(path, std::ios::binary);
    ASSERT_TRUE(c.ParseFromIstream(&in));
  }
  edit(c);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  ASSERT_TRUE(c.SerializeToOstream(&out));
}

}  // namespace

TEST(Checkpoint, RoundTripKeepsTheClassifier) {
  test::TempDir dir;
  const std::string path = dir.path() + "/m.pb";
  Model m = sample_model();
  save_checkpoint(m, path);
  EXPECT_THAT(m.model_id, ::testing::MatchesRegex("m-[0-9a-f]{16}"));
  const Model back = load_checkpoint(path);
  EXPECT_EQ(back.model_id, m.model_id);
  EXPECT_EQ(back.classifier.spec, m.classifier.spec);
  EXPECT_EQ(back.classifier.neuron.weights(), m.classifier.neuron.weights());
  EXPECT_EQ(back.provenance.run_index, 7u);
  const Eigen::Vector4d x(0.3, 1.0, -2.0, 5.0);
  EXPECT_DOUBLE_EQ(back.classifier.output(x), m.classifier.output(x));
}

TEST(Checkpoint, WrongFormatVersionIsRefused) {
  test::TempDir dir;
  const std::string path = dir.path() + "/m.pb";
  Model m = sample_model();
  save_checkpoint(m, path);
  rewrite(path, [](model::Checkpoint& c) { c.set_format_version(99); });
  EXPECT_THAT(load_error(path), HasSubstr("format_version 99 is not supported"));
}

TEST(Checkpoint, InconsistentOrCorruptedContentIsRefused) {
  test::TempDir dir;
  const std::string path = dir.path() + "/m.pb";
  Model m = sample_model();
  save_checkpoint(m, path);
  rewrite(path, [](model::Checkpoint& c) { c.add_weight(1.0); });
  EXPECT_THAT(load_error(path), HasSubstr("field weight has 5 values, the network needs 4"));
  save_checkpoint(m, path);
  rewrite(path, [](model::Checkpoint& c) { c.set_weight(1, std::nan("")); });
  EXPECT_THAT(load_error(path), HasSubstr("field weight[1] is not finite"));
  save_checkpoint(m, path);
  rewrite(path, [](model::Checkpoint& c) { c.set_bias(0.06); });
  EXPECT_THAT(load_error(path), HasSubstr("does not match the checkpoint's content"));
  std::ofstream(path) << "not protobuf at all, definitely";
  EXPECT_THAT(load_error(path), HasSubstr("not a model checkpoint"));
  EXPECT_THAT(load_error(dir.path() + "/missing.pb"), HasSubstr("cannot open model checkpoint"));
}

TEST(Checkpoint, ANetworkOfImpossibleShapeIsRefusedNamingTheField) {
  // The fuzzer's finding (tests/fuzz/corpus/checkpoint/window-overflow-finding.pb): a window
  // of 811 647 360 samples made the network's sizes overflow an int before any check.
  test::TempDir dir;
  const std::string path = dir.path() + "/m.pb";
  Model m = sample_model();
  save_checkpoint(m, path);
  rewrite(path, [](model::Checkpoint& c) { c.set_window(811647360); });
  EXPECT_THAT(load_error(path), HasSubstr("field window 811647360 is outside 1 ... 1024"));
  save_checkpoint(m, path);
  rewrite(path, [](model::Checkpoint& c) { c.set_window(1025); });
  EXPECT_THAT(load_error(path), HasSubstr("field window 1025 is outside 1 ... 1024"));
  save_checkpoint(m, path);
  rewrite(path, [](model::Checkpoint& c) { c.add_feature(c.feature(0)); });
  EXPECT_THAT(load_error(path), HasSubstr("field feature: value " + std::to_string(static_cast<int>(m.classifier.spec.features[0])) + " is listed twice"));
  // The fuzzer's own input is refused as well, by whichever check it meets first
  EXPECT_THAT(load_error(std::string(UPDRAFT_SOURCE_DIR) + "/tests/fuzz/corpus/checkpoint/window-overflow-finding.pb"),
              ::testing::Not(HasSubstr("no error")));
}

namespace {

// A learned detector of each kind on 3 summary inputs and a series of 8 s at 1 s.
Model detector_model(DetectorKind kind) {
  DetectorModel d;
  d.kind = kind;
  d.summary_scaling.mean = Eigen::Vector3d(0.1, -0.2, 1.5);
  d.summary_scaling.scale = Eigen::Vector3d(1.2, 0.8, 2.0);
  d.series_span_s = 8.0;
  d.series_step_s = 1.0;
  d.series_mean = Eigen::Vector2d(0.3, 0.1);
  d.series_scale = Eigen::Vector2d(1.1, 0.2);
  Rng rng(17);
  switch (kind) {
    case DetectorKind::kNeuron: d.neuron = TanhNeuron(Eigen::Vector3d(0.4, -0.3, 0.2), 0.1); break;
    case DetectorKind::kMlp: d.mlp = TanhMlp(3, 4); d.mlp->randomise(rng, 0.5); break;
    case DetectorKind::kConv:
      d.conv = TanhConv(2, 8, 2, 3, 2, 3);
      d.conv->randomise(rng, 0.5, WeightInit::kUniformRange);
      break;
  }
  d.rising_on = 0.4;
  d.rising_off = 0.1;
  d.sinking_below = -0.3;
  d.label_w_m_s = 0.5;
  Model m;
  m.detector = d;
  m.provenance = {"learned-unit", 5, 0.0, 2, "cost"};
  return m;
}

}  // namespace

TEST(Checkpoint, ALearnedDetectorOfEachKindRoundTripsAsVersion3) {
  test::TempDir dir;
  const Eigen::Vector3d summary(0.5, -1.0, 2.0);
  Eigen::VectorXd series(16);
  for (int i = 0; i < 16; ++i) series(i) = 0.1 * i - 0.4;
  for (auto kind : {DetectorKind::kNeuron, DetectorKind::kMlp, DetectorKind::kConv}) {
    const std::string path = dir.path() + "/" + detector_kind_name(kind) + ".pb";
    Model m = detector_model(kind);
    save_checkpoint(m, path);
    model::Checkpoint raw;
    {
      std::ifstream in(path, std::ios::binary);
      ASSERT_TRUE(raw.ParseFromIstream(&in));
    }
    EXPECT_EQ(raw.format_version(), kCheckpointFormatVersionDetector);
    const Model back = load_checkpoint(path);
    ASSERT_TRUE(back.detector) << detector_kind_name(kind);
    EXPECT_EQ(back.model_id, m.model_id);
    EXPECT_EQ(back.detector->kind, kind);
    EXPECT_EQ(back.detector->rising_on, 0.4);
    EXPECT_EQ(back.detector->rising_off, 0.1);
    EXPECT_EQ(back.detector->sinking_below, -0.3);
    EXPECT_EQ(back.provenance.run_index, 2u);
    // The same output, to the bit, for the same raw inputs.
    EXPECT_EQ(back.detector->output(summary, series), m.detector->output(summary, series)) << detector_kind_name(kind);
  }
  // Different kinds and weights have different ids.
  Model a = detector_model(DetectorKind::kNeuron), b = detector_model(DetectorKind::kMlp);
  save_checkpoint(a, dir.path() + "/a.pb");
  save_checkpoint(b, dir.path() + "/b.pb");
  EXPECT_NE(a.model_id, b.model_id);
}

TEST(Checkpoint, ABadLearnedDetectorIsRefusedNamingTheField) {
  test::TempDir dir;
  const std::string path = dir.path() + "/m.pb";
  auto error_after = [&](DetectorKind kind, const std::function<void(model::Checkpoint&)>& edit) {
    Model m = detector_model(kind);
    save_checkpoint(m, path);
    rewrite(path, edit);
    return load_error(path);
  };
  using C = model::Checkpoint;
  EXPECT_THAT(error_after(DetectorKind::kNeuron, [](C& c) { c.mutable_learned()->set_summary_scale(1, 0.0); }),
              HasSubstr("learned.summary_scale[1] must be > 0"));
  EXPECT_THAT(error_after(DetectorKind::kNeuron, [](C& c) { c.mutable_learned()->add_summary_mean(1.0); }),
              HasSubstr("summary_mean and summary_scale: 4 and 3 values"));
  EXPECT_THAT(error_after(DetectorKind::kNeuron, [](C& c) { c.mutable_learned()->set_weight(2, INFINITY); }),
              HasSubstr("learned.weight[2] is not finite"));
  EXPECT_THAT(error_after(DetectorKind::kNeuron, [](C& c) { c.mutable_learned()->add_weight(0.0); }),
              HasSubstr("weight: 4 values, the neuron needs 3"));
  EXPECT_THAT(error_after(DetectorKind::kMlp, [](C& c) { c.mutable_learned()->set_hidden_units(5); }),
              HasSubstr("the network needs 15, 5, 5"));
  EXPECT_THAT(error_after(DetectorKind::kMlp, [](C& c) { c.mutable_learned()->set_hidden_bias(3, std::nan("")); }),
              HasSubstr("learned.hidden_bias[3] is not finite"));
  EXPECT_THAT(error_after(DetectorKind::kConv, [](C& c) { c.mutable_learned()->set_conv_kernel(9); }),
              HasSubstr("a kernel within the series of 8"));
  EXPECT_THAT(error_after(DetectorKind::kConv, [](C& c) { c.mutable_learned()->add_conv_parameter(0.0); }),
              HasSubstr("conv_parameter: 23 values, the network needs 22"));
  EXPECT_THAT(error_after(DetectorKind::kConv, [](C& c) { c.mutable_learned()->set_series_step_s(0.0); }),
              HasSubstr("series_span_s 8 and series_step_s 0"));
  EXPECT_THAT(error_after(DetectorKind::kNeuron, [](C& c) { c.mutable_learned()->set_rising_on(1.5); }),
              HasSubstr("rising_on: 1.5 is outside (-1, 1)"));
  EXPECT_THAT(error_after(DetectorKind::kNeuron, [](C& c) { c.mutable_learned()->set_rising_off(0.6); }),
              HasSubstr("rising_off 0.6 must not exceed rising_on 0.4"));
  EXPECT_THAT(error_after(DetectorKind::kNeuron, [](C& c) { c.mutable_learned()->set_kind(static_cast<model::LearnedDetector::Kind>(7)); }),
              HasSubstr("kind: 7 is not NEURON, MLP or CONV"));
  EXPECT_THAT(error_after(DetectorKind::kNeuron, [](C& c) { c.clear_learned(); }),
              HasSubstr("format_version 3 without its learned detector"));
  // An edit that keeps the detector valid is caught by the content id.
  EXPECT_THAT(error_after(DetectorKind::kNeuron, [](C& c) { c.mutable_learned()->set_rising_on(0.45); }),
              HasSubstr("does not match the checkpoint's content"));
}
