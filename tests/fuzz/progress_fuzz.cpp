// libFuzzer: the farm's progress pipe as `updraft run` reads it, the bytes coming in pieces
// of any size. The first byte sets the pieces' size; the rest is the stream.
// Properties: how the stream is cut changes nothing (fed whole, the reader ends with the same
// newest sample and the same failure); and a sample it decoded, written again by the farm's
// own writer through a real pipe, is read back as itself.
#include <fcntl.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "dds/catalogue.h"
#include "dds/progress_pipe.h"

namespace {

namespace up = updraft::dds;

[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "progress_fuzz: property broken: %s\n", what);
  std::abort();
}

/// What the farm's writer sends of `p`: without its folder and instance.
std::string lean_cdr(updraft::sweep::SweepProgress p) {
  p.output_dir("");
  p.farm("");
  return up::encode_cdr(p);
}

/// `p` through ProgressPipeWriter, a pipe and a fresh reader.
void round_trip(const updraft::sweep::SweepProgress& p) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) broken("no pipe");
  bool written = false;
  {
    up::ProgressPipeWriter writer(fds[1]);
    written = writer.write(p);
  }
  std::string bytes;
  char buf[8192];
  close(fds[1]);
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) bytes.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  if (!written) {  // only a sample too long for one frame is not sent
    if (lean_cdr(p).size() + 4 <= up::ProgressPipeReader::kMaxFrameBytes) broken("a sample that fits was not written");
    return;
  }
  up::ProgressPipeReader reader;
  reader.feed(bytes);
  const auto back = reader.take();
  if (!reader.failed().empty() || !back) broken("the writer's own frame is not read back");
  if (lean_cdr(*back) != lean_cdr(p)) broken("the sample read back differs from the one written");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::size_t piece = data[0] % 64 + 1;
  const std::string_view stream(reinterpret_cast<const char*>(data + 1), size - 1);
  up::ProgressPipeReader whole;
  up::ProgressPipeReader in_pieces;
  whole.feed(stream);
  for (std::size_t at = 0; at < stream.size(); at += piece) in_pieces.feed(stream.substr(at, piece));
  const auto a = whole.take();
  const auto b = in_pieces.take();
  if (whole.failed() != in_pieces.failed()) broken("the failure depends on how the stream was cut");
  if (a.has_value() != b.has_value()) broken("the sample depends on how the stream was cut");
  if (a && up::encode_cdr(*a) != up::encode_cdr(*b)) broken("the newest sample depends on how the stream was cut");
  if (a) round_trip(*a);
  return 0;
}
