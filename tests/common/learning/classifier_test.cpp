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
