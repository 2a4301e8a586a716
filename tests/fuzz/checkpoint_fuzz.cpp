// libFuzzer: the model checkpoint loader, and a detection from what it loaded.
#include <cstddef>
#include <cstdint>
#include <string>

#include "learning/classifier.h"
#include "util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const auto model = updraft::learning::parse_checkpoint(bytes, "fuzz.pb");
    // A loaded model must be usable: one output from an input of its size.
    const Eigen::VectorXd x = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model.classifier.spec.input_count()));
    (void)model.classifier.output(x);
  } catch (const updraft::InputError&) {
  }
  return 0;
}
