#include "record.h"
#include "command.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <set>

#include "dds/catalogue.h"
#include "dds/recording.h"
#include "dds/security.h"
#include "dds/service.h"
#include "dds/topics.h"
#include "mcap/mcap.h"
#include "util/error.h"
#include "util/wall_clock.h"

namespace updraft::cli {
namespace {

/// The topics a command names, or by default every one that carries samples.
std::vector<const dds::CatalogueTopic*> chosen_topics(const std::vector<std::string>& names, const char* command) {
  std::vector<const dds::CatalogueTopic*> out;
  try {
    if (names.empty()) {
      for (const auto& t : dds::catalogue()) {
        if (!t.routed) out.push_back(&t);
      }
    }
    for (const auto& n : names) {
      const auto& t = dds::catalogue_topic(n);
      if (t.routed) {
        throw InputError(fmt::format("topic '{}' is routed to one instance's partition of a sweep and is not carried "
                                     "(these are: {})",
                                     n, dds::catalogue_names(false)));
      }
      if (std::find(out.begin(), out.end(), &t) == out.end()) out.push_back(&t);
    }
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", command, e.what()));
  }
  return out;
}

}  // namespace

int run_record(const RecordOptions& options) {
  if (!(options.chunk_s > 0 && options.chunk_s <= 3600)) {
    throw InputError(fmt::format("record: --chunk-s {} is out of range (0, 3600] s", options.chunk_s));
  }
  const auto topics = chosen_topics(options.topics, "record");
  dds::StopSignal stop;
  const auto security = dds::security_for(options.security, "subscriber");
  dds::Recording recording(options.file);
  std::vector<std::uint16_t> channels;
  for (const auto* t : topics) channels.push_back(recording.channel(*t));

  struct Arrival {
    std::size_t topic;
    dds::RawSample sample;
    std::uint64_t received_ns;
  };
  dds::Inbox<Arrival> inbox(stop);
  // Samples waiting to be written at most: beyond, dropped and counted (a disk slower than the
  // domain would otherwise grow the recorder's memory without bound).
  constexpr std::uint64_t kMaxPending = 200000;
  std::atomic<std::uint64_t> pending{0}, dropped{0};
  dds::Participant participant(dds::resolve_domain_id(options.domain), dds::resolve_profiles_file(options.qos),
                               "updraft-record", security ? &*security : nullptr);
  std::vector<std::unique_ptr<dds::RawReader>> readers;
  for (std::size_t i = 0; i < topics.size(); ++i) {
    readers.push_back(std::make_unique<dds::RawReader>(participant, *topics[i], [&, i](const dds::RawSample& s) {
      if (pending.fetch_add(1) >= kMaxPending) {
        pending.fetch_sub(1);
        dropped.fetch_add(1);
        return;
      }
      inbox.push({i, s, util::unix_time_ns()});
    }));
  }
  spdlog::info("recording {} topic(s) of DDS domain {} into {}", topics.size(), participant.domain_id(), options.file);
  std::set<std::size_t> announced;
  const auto write_arrivals = [&] {
    for (auto& a : inbox.take()) {
      pending.fetch_sub(1);
      if (announced.insert(a.topic).second) spdlog::info("record: first sample of {}", topics[a.topic]->topic);
      recording.write(channels[a.topic], std::move(a.sample.cdr), a.received_ns, a.sample.source_time_ns);
    }
  };
  const auto period = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::duration<double>(options.chunk_s));
  auto next_chunk = std::chrono::steady_clock::now() + period;
  while (!stop.stop_requested()) {
    stop.wait_for(std::chrono::milliseconds(100));
    write_arrivals();
    if (std::chrono::steady_clock::now() >= next_chunk) {
      recording.end_chunk();
      next_chunk = std::chrono::steady_clock::now() + period;
    }
  }
  readers.clear();  // no more arrivals: what came in before the signal is written, then the file closed
  write_arrivals();
  recording.close();
  const auto& stats = recording.statistics();
  spdlog::info("recorded {} messages on {} topic(s) in {} chunk(s) into {} ({} bytes)", stats.message_count,
               stats.channel_message_counts.size(), stats.chunk_count, options.file, recording.bytes_written());
  if (dropped.load() > 0) {
    spdlog::warn("record: {} samples dropped: more than {} waited to be written (the file's disk is slower than the "
                 "domain)",
                 dropped.load(), kMaxPending);
  }
  return 0;
}

int run_play(const PlayOptions& options) {
  if (!(options.speed >= 0 && options.speed <= 1e6)) {
    throw InputError(fmt::format("play: --speed {} is out of range [0, 1e6] (0 = as fast as possible)", options.speed));
  }
  std::set<std::string> wanted;
  for (const auto* t : chosen_topics(options.topics, "play")) wanted.insert(t->topic);
  dds::StopSignal stop;
  dds::Participant participant(dds::resolve_domain_id(options.domain), dds::resolve_profiles_file(options.qos),
                               "updraft-play", nullptr);
  std::map<std::uint16_t, std::unique_ptr<dds::RawWriter>> writers;  // by channel id
  std::map<std::uint16_t, std::string> schema_names;
  std::map<std::uint16_t, std::string> topic_of;
  std::uint64_t played = 0, refused = 0;
  bool started = false;
  std::uint64_t first_log_ns = 0;
  std::chrono::steady_clock::time_point start;
  const auto scan = mcap::read(
      options.file,
      {[&](const mcap::Schema& s) { schema_names[s.id] = s.name; },
       [&](const mcap::Channel& ch) {
         if (!wanted.count(ch.topic) || writers.count(ch.id)) return;
         const auto& t = dds::catalogue_topic(ch.topic);
         if (ch.message_encoding != "cdr" || schema_names[ch.schema_id] != t.type) {
           spdlog::warn("play: channel {} is {} with schema '{}', not {} as cdr: skipped", ch.topic, ch.message_encoding,
                        schema_names[ch.schema_id], t.type);
           return;
         }
         writers[ch.id] = std::make_unique<dds::RawWriter>(participant, t);
         topic_of[ch.id] = ch.topic;
         if (t.topic == dds::Topic<sweep::ServiceStatus>::kName) {
           // A presence sample is its writer's claim about itself: the services and the web
           // view take one only from the instance it names (wire::check), so a replayed roster
           // never joins a live sweep as the processes it names.
           spdlog::info("play: presence goes to the default partition, for echo, the bridge and foreign readers; "
                        "the farm, the workers and the web view refuse it (not from the instance it names)");
         }
       },
       [&](const mcap::Message& m) {
         if (stop.stop_requested()) return;
         const auto w = writers.find(m.channel_id);
         if (w == writers.end()) return;
         if (!started) {
           started = true;
           if (options.wait_readers > 0) {
             for (auto& [id, writer] : writers) {
               if (!writer->wait_for_readers(options.wait_readers, std::chrono::seconds(30))) {
                 spdlog::warn("play: {} has {} of {} readers after 30 s; playing anyway", topic_of[id], writer->matched(),
                              options.wait_readers);
               }
             }
           }
           first_log_ns = m.log_time_ns;
           start = std::chrono::steady_clock::now();
         }
         if (options.speed > 0 && m.log_time_ns > first_log_ns) {
           const auto due = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                        std::chrono::nanoseconds(m.log_time_ns - first_log_ns) / options.speed);
           const auto wait = due - std::chrono::steady_clock::now();
           if (wait > std::chrono::steady_clock::duration::zero() &&
               stop.wait_for(std::chrono::duration_cast<std::chrono::milliseconds>(wait))) {
             return;
           }
         }
         if (w->second->write(m.data, m.publish_time_ns)) {
           ++played;
         } else if (refused++ == 0) {
           spdlog::warn("play: a message of {} (sequence {}) is not a sample of its type: skipped", topic_of[m.channel_id],
                        m.sequence);
         }
       }});
  for (auto& [id, writer] : writers) writer->wait_for_acknowledgments(std::chrono::seconds(5));
  spdlog::info("played {} messages of {} topic(s) from {}{}", played, writers.size(), options.file,
               refused ? fmt::format(" ({} refused)", refused) : "");
  if (stop.stop_requested()) return 130;
  if (!scan.error.empty()) {
    spdlog::error("play: {}; the {} messages before it were played", scan.error, played);
    return 1;
  }
  return 0;
}

namespace {

CommandRun add_record(CLI::App& app) {
  auto options = std::make_shared<RecordOptions>();
  auto* c = app.add_subcommand("record", "record updraft's topics of a DDS domain into an MCAP file until Ctrl-C");
  c->add_option("file", options->file, "MCAP file to write")->required();
  c->add_option("--topics", options->topics,
                "topics to record (default: all but the sweep's routed ones): " + dds::catalogue_names(false))
      ->delimiter(',');
  add_dds_options(*c, options->domain, options->qos);
  c->add_option("--security", options->security, "PKI folder: read as the subscriber role, under DDS-Security");
  c->add_option("--chunk-s", options->chunk_s, "a chunk reaches the file at least this often (s)")->capture_default_str();
  return [options] { return run_record(*options); };
}

CommandRun add_play(CLI::App& app) {
  auto options = std::make_shared<PlayOptions>();
  auto* c = app.add_subcommand("play", "publish an MCAP recording over DDS again, with its original timing");
  c->add_option("file", options->file, "MCAP file (updraft record, or any with updraft's topics as cdr)")
      ->required()
      ->check(CLI::ExistingFile);
  c->add_option("--topics", options->topics, "topics to play (default: all of the file's updraft topics)")->delimiter(',');
  c->add_option("--speed", options->speed, "recorded seconds per wall second (0 = as fast as possible)")
      ->capture_default_str();
  c->add_option("--wait-readers", options->wait_readers,
                "before the first sample, wait up to 30 s for this many readers of each topic")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  add_dds_options(*c, options->domain, options->qos);
  return [options] { return run_play(*options); };
}

[[maybe_unused]] const bool kRecordRegistered = register_command({50, "record", add_record}) && register_command({60, "play", add_play});

}  // namespace

}  // namespace updraft::cli
