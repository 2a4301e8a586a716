#include "echo.h"
#include "command.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <cstdio>
#include <map>
#include <memory>

#include "dds/catalogue.h"
#include "dds/dynamic.h"
#include "dds/pubsub.h"
#include "dds/security.h"
#include "dds/service.h"
#include "util/error.h"

namespace updraft::cli {
using dds::Inbox;
std::string echo_topics() { return dds::catalogue_names(); }

int echo(const EchoOptions& options) {
  const dds::CatalogueTopic* found = nullptr;
  try {
    found = &dds::catalogue_topic(options.topic);
  } catch (const InputError& e) {
    throw InputError(fmt::format("echo: {}", e.what()));
  }
  dds::StopSignal stop;
  const auto security = dds::security_for(options.security, "subscriber");
  const dds::CatalogueTopic& t = *found;
  dds::TopicNaming naming{t.topic, ""};
  if (options.ros_naming) naming = dds::ros_naming(t.topic, t.type);
  long printed = 0;
  // Per writer, the last sequence number printed: a new participant (after a handshake that
  // never finished, see dds::with_participant_renewal) gets a durable writer's history again,
  // and what was printed is not printed twice.
  std::map<std::string, std::int64_t> last_printed;
  const auto make = [&] {
    return std::make_unique<dds::Participant>(dds::resolve_domain_id(options.domain),
                                              dds::resolve_profiles_file(options.qos), "updraft-echo",
                                              security ? &*security : nullptr);
  };
  dds::with_participant_renewal(
      stop, make,
      [&](dds::Participant& participant) {
        // The listener only converts and queues; printing (a blocking write to a pipe that may
        // be slow) happens on this thread, so a slow consumer never holds up the reader.
        struct Sample {
          nlohmann::ordered_json json;
          std::string writer;
          std::int64_t sequence;
          dds::DynamicReader::Times times;
        };
        Inbox<Sample> inbox(stop);
        dds::DynamicReader reader(participant, naming.topic, t.type, naming.type, t.profile, t.partitions,
                                  [&](const nlohmann::ordered_json& sample, const std::string& writer, std::int64_t seq,
                                      const dds::DynamicReader::Times& times) { inbox.push({sample, writer, seq, times});
                                  });
        bool announced = false;
        while (!stop.stop_requested() && (options.count < 0 || printed < options.count)) {
          if (!announced && reader.matched() > 0) {
            announced = true;
            spdlog::info("echo {}: matched {} writer(s)", naming.topic, reader.matched());
          }
          for (const auto& s : inbox.take()) {
            if (options.count >= 0 && printed >= options.count) break;
            auto [at, fresh] = last_printed.emplace(s.writer, s.sequence);
            if (!fresh) {
              if (s.sequence <= at->second) continue;
              at->second = s.sequence;
            }
            if (options.times || options.writer) {
              nlohmann::ordered_json line{{"sample", s.json}};
              if (options.times) {
                line["source_time_ns"] = s.times.source_ns;
                line["reception_time_ns"] = s.times.reception_ns;
              }
              if (options.writer) {
                line["writer"] = s.writer;
                line["sequence"] = s.sequence;
              }
              std::fputs((line.dump() + "\n").c_str(), stdout);
            } else {
              std::fputs((s.json.dump() + "\n").c_str(), stdout);
            }
            ++printed;
          }
          std::fflush(stdout);
          stop.wait_for(std::chrono::milliseconds(100));
        }
        return 0;
      },
      dds::RenewalPolicy::from_environment());
  return 0;
}

namespace {

CommandRun add_echo(CLI::App& app) {
  auto options = std::make_shared<EchoOptions>();
  auto* c = app.add_subcommand("echo", "print every sample of one of updraft's topics as a JSON line");
  c->add_option("topic", options->topic, "one of: " + echo_topics())->required();
  add_dds_options(*c, options->domain, options->qos);
  c->add_option("--count", options->count, "stop after this many samples");
  c->add_flag("--times", options->times,
              "each line as {sample, source_time_ns, reception_time_ns}: when it was written and when it arrived");
  c->add_flag("--writer", options->writer,
              "each line as {sample, writer, sequence}: the writer's GUID and the sample's sequence number there");
  c->add_flag("--ros-naming", options->ros_naming, "the topic under ROS 2 names (rt/ prefix, dds_ type)");
  c->add_option("--security", options->security, "PKI folder: read as the subscriber role, under DDS-Security");
  return [options] { return echo(*options); };
}

[[maybe_unused]] const bool kEchoRegistered = register_command({40, "echo", add_echo});

}  // namespace

}  // namespace updraft::cli
