#include "web.h"
#include "command.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <memory>

#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"
#include "experiment/live_view.h"
#include "farm/presence.h"
#include "util/error.h"

// Last, and without its resolver macro: <resolv.h> (through httplib.h) defines `_res`,
// which Eigen uses as a parameter name.
#include <httplib.h>
#undef _res

namespace updraft::cli {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

std::string assets_dir(const WebOptions& o) {
  if (!o.assets.empty()) return o.assets;
  if (const char* env = std::getenv("UPDRAFT_WEB_DIR"); env && *env) return env;
  return std::string(UPDRAFT_SOURCE_DIR) + "/web";
}

std::string read_whole(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

struct WebServer::Impl {
  Impl(dds::Participant& participant, const WebOptions& o)
      : options(o),
        assets(assets_dir(o)),
        states(participant,
               [this](const msg::LiveFlightState& s, const auto& info) {
                 if (!drops.admit(dds::check(s), info, "a flight state")) return;
                 update([&] { view.on_state(s.aircraft_id(), s.time_us(), s.x_m(), s.y_m(), s.z_m()); });
               }),
        detections(
            participant,
            [this](const msg::ThermalDetection& d, const auto& info) {
              if (!drops.admit(dds::check(d), info, "a detection")) return;
              update([&] { view.on_detection(d.aircraft_id(), d.measured_time_us(), d.verdict(), d.output()); });
            },
            {}, {}, dds::Topic<msg::ThermalDetection>::kProfile, naming(o)),
        air(
            participant,
            [this](const msg::LiveAirBatch& a, const auto& info) {
              if (!drops.admit(dds::check(a), info, "live air")) return;
              update([&] {
                for (std::size_t i = 0; i < a.aircraft_id().size(); ++i) {
                  view.on_air(a.aircraft_id()[i], a.time_us(), a.vertical_m_s()[i]);
                }
              });
            },
            {"glider.*"}),
        thermals(participant,
                 [this](const msg::LiveThermalField& f, const auto& info) {
                   if (!drops.admit(dds::check(f), info, "a thermal field")) return;
                   std::vector<experiment::LiveView::Thermal> list;
                   for (std::size_t i = 0; i < f.x_m().size(); ++i) {
                     list.push_back({f.x_m()[i], f.y_m()[i], f.radius_m()[i], f.peak_m_s()[i]});
                   }
                   update([&] { view.on_thermals(f.time_us(), std::move(list)); });
                 }),
        progress(participant,
                 [this](const sweep::SweepProgress& p, const auto&) {
                   update([&] {
                     view.on_progress({p.sweep_id(), p.runs_done(), p.runs_total(), p.workers_alive(), p.runs_per_s(),
                                       p.complete(), p.waiting_for()});
                   });
                 }),
        presence(
            participant,
            [this](const sweep::ServiceStatus& s, const auto& info) {
              if (!drops.admit(dds::check(s, dds::sender_instance(info)), info, "a service status")) return;
              update([&] { view.on_service(farm::role_name(*farm::role_of(s.role())), s.name(), s.instance(), true); });
            },
            {},
            [this](const eprosima::fastdds::dds::LivelinessChangedStatus& status) {
              if (status.alive_count_change == 0) return;
              const std::string instance = dds::instance_of_handle(status.last_publication_handle);
              update([&] { view.on_service("", "", instance, status.alive_count_change > 0); });
            }) {
    if (!fs::is_regular_file(fs::path(assets) / "index.html")) {
      throw InputError(fmt::format("{}: no index.html (the web view's files; set UPDRAFT_WEB_DIR)", assets));
    }
    routes();
    if (!server.bind_to_port(options.bind, options.port)) {
      throw InputError(fmt::format("web view: cannot listen on {}:{} (in use, or not an address of this host)", options.bind,
                                   options.port));
    }
    thread = std::thread([this] { server.listen_after_bind(); });
  }

  ~Impl() {
    {
      std::lock_guard lock(mutex);
      stopping = true;
    }
    changed.notify_all();
    server.stop();
    if (thread.joinable()) thread.join();
  }

  static std::optional<dds::TopicNaming> naming(const WebOptions& o) {
    if (!o.ros_naming) return std::nullopt;
    return dds::ros_naming(dds::Topic<msg::ThermalDetection>::kName, msg::ThermalDetectionPubSubType().getName());
  }

  template <class F>
  void update(F&& f) {
    {
      std::lock_guard lock(mutex);
      f();
    }
    changed.notify_all();
  }

  std::string snapshot() {
    std::lock_guard lock(mutex);
    return view.snapshot().dump();
  }

  void routes() {
    static const std::map<std::string, std::pair<std::string, std::string>> kFiles{
        {"/", {"index.html", "text/html; charset=utf-8"}},
        {"/index.html", {"index.html", "text/html; charset=utf-8"}},
        {"/app.js", {"app.js", "text/javascript; charset=utf-8"}},
        {"/style.css", {"style.css", "text/css; charset=utf-8"}},
    };
    for (const auto& [route, file] : kFiles) {
      const auto [name, type] = file;
      server.Get(route, [this, name = name, type = type](const httplib::Request&, httplib::Response& res) {
        const fs::path p = fs::path(assets) / name;
        if (!fs::is_regular_file(p)) {
          res.status = 404;
          res.set_content(name + " is missing from " + assets + "\n", "text/plain");
          return;
        }
        res.set_content(read_whole(p), type);
      });
    }
    server.Get("/api/snapshot", [this](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-store");
      res.set_content(snapshot(), "application/json");
    });
    // Server-sent events: a snapshot whenever something changed, at most 4 a second; a
    // comment line every second otherwise, so that a gone client is noticed.
    server.Get("/events", [this](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-store");
      res.set_chunked_content_provider("text/event-stream", [this, sent = std::uint64_t{0}](std::size_t,
                                                                                               httplib::DataSink& sink) mutable {
        std::string payload;
        {
          std::unique_lock lock(mutex);
          changed.wait_for(lock, 1s, [&] { return stopping || view.version() != sent; });
          if (stopping) return false;
          if (view.version() != sent) {
            sent = view.version();
            payload = "event: snapshot\ndata: " + view.snapshot().dump() + "\n\n";
          }
        }
        if (payload.empty()) payload = ": alive\n\n";
        if (!sink.write(payload.data(), payload.size())) return false;
        std::this_thread::sleep_for(250ms);
        return true;
      });
    });
    // Anything else: not found, or a method this view does not take.
    auto not_allowed = [](const httplib::Request& req, httplib::Response& res) {
      res.status = 405;
      res.set_header("Allow", "GET");
      res.set_content(req.method + " is not allowed here\n", "text/plain");
    };
    server.Post(".*", not_allowed);
    server.Put(".*", not_allowed);
    server.Delete(".*", not_allowed);
    server.Patch(".*", not_allowed);
    server.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
      if (res.status == 404) res.set_content("no " + req.path + " here\n", "text/plain");
    });
    server.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
      res.status = 500;
      res.set_content("internal error\n", "text/plain");
    });
  }

  WebOptions options;
  std::string assets;
  std::mutex mutex;
  std::condition_variable changed;
  bool stopping = false;
  experiment::LiveView view;
  dds::DropLog drops;
  httplib::Server server;
  std::thread thread;
  // Readers last: destroyed first.
  dds::Reader<msg::LiveFlightState> states;
  dds::Reader<msg::ThermalDetection> detections;
  dds::Reader<msg::LiveAirBatch> air;
  dds::Reader<msg::LiveThermalField> thermals;
  dds::Reader<sweep::SweepProgress> progress;
  dds::Reader<sweep::ServiceStatus> presence;
};

WebServer::WebServer(dds::Participant& participant, const WebOptions& options)
    : impl_(std::make_unique<Impl>(participant, options)) {}

WebServer::~WebServer() = default;

std::string WebServer::url() const { return fmt::format("http://{}:{}/", impl_->options.bind, impl_->options.port); }

int run_web(const WebOptions& options) {
  dds::StopSignal stop;
  dds::Participant participant(dds::resolve_domain_id(options.domain), dds::resolve_profiles_file(options.qos),
                               "updraft-web");
  WebServer server(participant, options);
  spdlog::info("web view of DDS domain {} at {}", participant.domain_id(), server.url());
  while (!stop.wait_for(500ms)) {
  }
  return 0;
}

namespace {

CommandRun add_web(CLI::App& app) {
  auto options = std::make_shared<WebOptions>();
  auto* c = app.add_subcommand("web", "serve a live web view of what a DDS domain carries (gliders, thermals, sweeps)");
  c->add_option("--port", options->port, "port")->capture_default_str()->check(CLI::Range(1, 65535));
  c->add_option("--bind", options->bind, "address to listen on (localhost unless told otherwise)")->capture_default_str();
  add_dds_options(*c, options->domain, options->qos);
  c->add_flag("--ros-naming", options->ros_naming, "read detections under ROS 2 names");
  return [options] { return run_web(*options); };
}

[[maybe_unused]] const bool kWebRegistered = register_command({90, "web", add_web});

}  // namespace

}  // namespace updraft::cli
