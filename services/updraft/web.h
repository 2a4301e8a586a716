#pragma once
/// The live web view: a page served over HTTP that shows what a DDS domain carries, pushed
/// to the browser as it happens (server-sent events): the gliders' tracks coloured by
/// verdict, the thermals' truth, a time series of network output and true w per glider, a
/// sweep's progress, the services present. `updraft web` serves any running domain;
/// `updraft live --web PORT` serves its own flight.

#include <memory>
#include <optional>
#include <string>

#include "dds/participant.h"

namespace updraft::cli {

struct WebOptions {
  int port = 8080;
  std::string bind = "127.0.0.1";  ///< localhost unless told otherwise
  std::optional<int> domain;
  std::string qos;
  bool ros_naming = false;  ///< read detections under ROS 2 names
  std::string assets;       ///< the page's files; default UPDRAFT_WEB_DIR, else the sources' web/
};

class WebServer {
 public:
  /// Subscribes on `participant` and listens; throws InputError when it cannot bind.
  WebServer(dds::Participant& participant, const WebOptions& options);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;
  std::string url() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// `updraft web`: serves until Ctrl-C; returns the exit code.
int run_web(const WebOptions& options);

}  // namespace updraft::cli
