// What a participant renewal costs in resident memory: a process makes a participant with a
// writer and a reader of live flight states, sends SAMPLES through them, deletes it all, and
// does so RENEWALS times, printing VmRSS with the participant there and after each (and, with --trim, after glibc's
// malloc_trim gives the freed heap back). With --overlap, each new participant is made
// before the old one is deleted, as a renewal after a lost Discovery Server does. A leak
// grows with every renewal; memory that the allocator keeps for reuse shows as a step
// after the first and then stays.
//   renewal_memory [--renewals N] [--samples N] [--domain D] [--trim] [--overlap]
#include <malloc.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <thread>

#include "dds/pubsub.h"
#include "dds/service.h"

namespace {

long rss_kb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  }
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  int renewals = 10, samples = 2000, domain = 97;
  bool trim = false, overlap = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--trim") {
      trim = true;
    } else if (a == "--overlap") {
      overlap = true;
    } else if (i + 1 < argc && a == "--renewals") {
      renewals = std::atoi(argv[++i]);
    } else if (i + 1 < argc && a == "--samples") {
      samples = std::atoi(argv[++i]);
    } else if (i + 1 < argc && a == "--domain") {
      domain = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: renewal_memory [--renewals N] [--samples N] [--domain D] [--trim] [--overlap]\n");
      return 2;
    }
  }
  const std::string profiles = updraft::dds::resolve_profiles_file("");
  std::printf("renewal  alive_kb  rss_kb%s\n", trim ? "  rss_after_trim_kb" : "");
  std::printf("%7d  %8s  %6ld\n", 0, "-", rss_kb());
  long alive_kb = 0;  // with the participant still there, its samples sent
  // One participant's life: a writer and a reader of live flight states, `samples` sent
  // through them; what it leaves when deleted is what a renewal leaves.
  const auto live = [&](updraft::dds::Participant& participant) {
    updraft::dds::Writer<updraft::msg::LiveFlightState> writer(participant);
    updraft::dds::Reader<updraft::msg::LiveFlightState> reader(
        participant, [](const updraft::msg::LiveFlightState&, const eprosima::fastdds::dds::SampleInfo&) {});
    writer.wait_for_readers(1, std::chrono::seconds(10));
    updraft::msg::LiveFlightState s;
    s.aircraft_id("renewal-memory");
    for (int i = 0; i < samples; ++i) {
      s.time_us(static_cast<std::uint64_t>(i) * 100000);
      writer.write(s);
    }
    writer.wait_for_acknowledgments(std::chrono::seconds(10));
    alive_kb = rss_kb();
  };
  const auto make = [&] { return std::make_unique<updraft::dds::Participant>(domain, profiles, "renewal-memory"); };
  std::unique_ptr<updraft::dds::Participant> kept = overlap ? make() : nullptr;
  if (kept) live(*kept);
  for (int r = 1; r <= renewals; ++r) {
    {
      auto participant = make();
      live(*participant);
      if (overlap) std::swap(kept, participant);  // the old one goes once the new one is there
    }
    const long after = rss_kb();
    if (trim) {
      malloc_trim(0);
      std::printf("%7d  %8ld  %6ld  %6ld\n", r, alive_kb, after, rss_kb());
    } else {
      std::printf("%7d  %8ld  %6ld\n", r, alive_kb, after);
    }
    std::fflush(stdout);
  }
  return 0;
}
