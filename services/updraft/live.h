#pragma once
/// `updraft live`: gliders fly the experiment's route through its thermal field, the
/// detector runs its method on what they measure, and the detections are scored against the
/// air's truth into an output folder.

#include <optional>
#include <string>

#include "detection/detectors.h"

namespace updraft::cli {

struct LiveOptions {
  std::string experiment;
  std::string model;  ///< checkpoint; empty = train one first where the method needs one
  std::string method = detection::kDefaultMethodName;  ///< the detector's --method
  std::string polar;              ///< the detector's --polar (empty: fitted to the aircraft)
  std::string out_dir;
  unsigned gliders = 1;
  std::optional<int> domain;
  std::string qos;
  bool ros_naming = false;
  bool plots = true;
  std::optional<double> real_time_factor;  ///< overrides the live block's
  int web_port = 0;  ///< >0: serve the live web view here while flying
  std::string web_bind = "127.0.0.1";  ///< the web view's and the Foxglove bridge's address
  std::optional<int> foxglove_port;  ///< serve the flight to Foxglove here while flying (updraft bridge; 0: any free port)
  std::string security;  ///< PKI folder: every process under DDS-Security (this one as subscriber)
  /// Fly only once this many readers of the detections topic (other programs') have been
  /// discovered, so that they see the flight from its first step.
  unsigned wait_subscribers = 0;
};

int run_live(const LiveOptions& options);

}  // namespace updraft::cli
