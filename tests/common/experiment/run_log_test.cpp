// The farm's run log: what survives a crash, what a torn or corrupt file does on reopen.
#include "experiment/run_log.h"
#include "state.pb.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "support/subprocess.h"
#include "util/error.h"

namespace {

using updraft::InputError;
using updraft::experiment::RunLog;
using updraft::experiment::RunLogShape;
using updraft::test::TempDir;
using ::testing::HasSubstr;

const RunLogShape kShape{"s-0123456789abcdef", 3, 10, 4};

using Runs = std::map<std::pair<std::size_t, std::uint32_t>, std::vector<double>>;

Runs reopen(const std::string& dir, RunLogShape shape = kShape, std::uint64_t* cut = nullptr) {
  Runs got;
  RunLog log(dir, shape, [&](std::size_t a, std::uint32_t r, std::vector<double> y) { got[{a, r}] = std::move(y); });
  if (cut) *cut = log.cut_bytes();
  return got;
}

std::vector<double> outputs_of(std::size_t a, std::uint32_t r) {
  return {0.1 * static_cast<double>(a), -1.0 / (r + 1.0), 1e-300, static_cast<double>(a * 100 + r)};
}

/// Writes runs (0, 0) ... (0, n-1) and returns the log file's size after each.
std::vector<std::uintmax_t> write_runs(const std::string& dir, std::uint32_t n) {
  std::vector<std::uintmax_t> sizes;
  RunLog log(dir, kShape, [](auto, auto, auto) {});
  sizes.push_back(std::filesystem::file_size(log.path()));
  for (std::uint32_t r = 0; r < n; ++r) {
    log.append(0, r, outputs_of(0, r));
    log.flush();
    sizes.push_back(std::filesystem::file_size(log.path()));
  }
  return sizes;
}

void flip_byte(const std::string& path, std::uintmax_t at) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(at));
  char c = 0;
  f.read(&c, 1);
  c = static_cast<char>(c ^ 0x10);
  f.seekp(static_cast<std::streamoff>(at));
  f.write(&c, 1);
}

}  // namespace

TEST(RunLog, WhatWasFlushedComesBackBitForBit) {
  TempDir tmp;
  write_runs(tmp.path(), 5);
  const Runs got = reopen(tmp.path());
  ASSERT_EQ(got.size(), 5u);
  for (std::uint32_t r = 0; r < 5; ++r) EXPECT_EQ(got.at({0, r}), outputs_of(0, r));
}

TEST(RunLog, ATornLastRecordIsCutAndTheRestKept) {
  // GIVEN a log of 5 runs whose last record was torn by a crash mid-write (every cut inside it)
  TempDir tmp;
  const auto sizes = write_runs(tmp.path(), 5);
  const std::string path = tmp.path() + "/runs.log";
  for (std::uintmax_t end = sizes[4] + 1; end < sizes[5]; end += 7) {
    const std::string copy = tmp.path() + "/copy";
    std::filesystem::remove_all(copy);
    std::filesystem::create_directories(copy);
    std::filesystem::copy_file(path, copy + "/runs.log");
    std::filesystem::resize_file(copy + "/runs.log", end);
    // WHEN it is reopened
    std::uint64_t cut = 0;
    const Runs got = reopen(copy, kShape, &cut);
    // THEN the four whole runs come back, the torn bytes are cut, and appending goes on
    EXPECT_EQ(got.size(), 4u) << "cut at " << end;
    EXPECT_EQ(cut, end - sizes[4]);
    EXPECT_EQ(std::filesystem::file_size(copy + "/runs.log"), sizes[4]);
  }
}

TEST(RunLog, ACorruptRecordEndsTheLogThereAndNothingWrongIsCounted) {
  // GIVEN a log of 5 runs with one bit flipped inside run 2's outputs (a bad sector)
  TempDir tmp;
  const auto sizes = write_runs(tmp.path(), 5);
  flip_byte(tmp.path() + "/runs.log", sizes[2] + 20);
  // WHEN it is reopened
  std::uint64_t cut = 0;
  const Runs got = reopen(tmp.path(), kShape, &cut);
  // THEN runs 0 and 1 come back; run 2, whose CRC fails, and everything after it is cut
  // (and recomputed by the farm): no run is restored with other bytes than it had
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got.at({0, 1}), outputs_of(0, 1));
  EXPECT_EQ(cut, sizes[5] - sizes[2]);
  // AND what is appended afterwards comes back too
  {
    RunLog log(tmp.path(), kShape, [](auto, auto, auto) {});
    log.append(2, 9, outputs_of(2, 9));
    log.flush();
  }
  const Runs again = reopen(tmp.path());
  EXPECT_EQ(again.size(), 3u);
  EXPECT_EQ(again.at({2, 9}), outputs_of(2, 9));
}

TEST(RunLog, ACorruptHeaderIsAnErrorNamingTheFileNotAFreshStart) {
  // GIVEN a log of 5 runs whose header has a flipped bit
  TempDir tmp;
  const auto sizes = write_runs(tmp.path(), 5);
  flip_byte(tmp.path() + "/runs.log", 12);
  // THEN opening it is an error that names the file, and the file is left as it was
  try {
    reopen(tmp.path());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(tmp.path() + "/runs.log: the header is corrupt"));
  }
  EXPECT_EQ(std::filesystem::file_size(tmp.path() + "/runs.log"), sizes[5]);
}

TEST(RunLog, AHeaderLengthThatRunsPastTheEndWithRunsAfterItIsCorruptNotTorn) {
  // GIVEN a log of 5 runs whose header's length field has a flipped bit (4 kB more: past the
  // end of the file, as a header torn at its first write would look)
  TempDir tmp;
  const auto sizes = write_runs(tmp.path(), 5);
  ASSERT_LT(sizes[5], sizes[0] + 4096);
  flip_byte(tmp.path() + "/runs.log", 1);
  // THEN it is an error that names the file, and its runs are left as they were
  try {
    reopen(tmp.path());
    FAIL() << "the log was made anew: its 5 runs are gone";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(tmp.path() + "/runs.log: the header is corrupt"));
  }
  EXPECT_EQ(std::filesystem::file_size(tmp.path() + "/runs.log"), sizes[5]);
}

TEST(RunLog, AnEmptyOrTornHeaderStartsAfresh) {
  // A crash while the header itself was first written: no run can follow it.
  TempDir tmp;
  const auto sizes = write_runs(tmp.path(), 0);
  for (std::uintmax_t end : {std::uintmax_t{0}, std::uintmax_t{3}, sizes[0] - 1}) {
    std::filesystem::resize_file(tmp.path() + "/runs.log", end);
    EXPECT_TRUE(reopen(tmp.path()).empty());
    EXPECT_EQ(std::filesystem::file_size(tmp.path() + "/runs.log"), sizes[0]);
  }
}

TEST(RunLog, AnotherSweepsOrShapesLogIsRefused) {
  TempDir tmp;
  write_runs(tmp.path(), 2);
  RunLogShape other = kShape;
  other.sweep_id = "s-fedcba9876543210";
  EXPECT_THAT([&] { reopen(tmp.path(), other); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("holds the state of sweep s-0123456789abcdef")));
  other = kShape;
  other.grid_points = 5;
  EXPECT_THAT([&] { reopen(tmp.path(), other); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("a log of 3 alphas x 10 runs x 4 outputs, not 3 x 10 x 5")));
}

TEST(RunLog, ALogOfTheFirstFormatIsNamedAsSuch) {
  // GIVEN a log as the first format wrote it: a header framed by its length alone
  TempDir tmp;
  updraft::state::StateHeader h;
  h.set_format_version(1);
  h.set_sweep_id(kShape.sweep_id);
  const std::string bytes = h.SerializeAsString();
  std::ofstream out(tmp.path() + "/runs.log", std::ios::binary);
  const char len[4] = {static_cast<char>(bytes.size()), 0, 0, 0};
  out.write(len, 4);
  out << bytes;
  out.close();
  EXPECT_THAT([&] { reopen(tmp.path()); }, ::testing::ThrowsMessage<InputError>(HasSubstr("a run log of format 1")));
}
