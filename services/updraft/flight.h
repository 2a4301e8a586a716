#pragma once
/// `updraft flight FILE.igc`: every detector on a real flight log, scored against the
/// pilot's circling climbs, into a report folder. `updraft replay FILE.igc`: the log as
/// live flight states on DDS, with its own timestamps, for the detector and any subscriber.

#include <optional>
#include <string>

#include "detection/sink_polar.h"

namespace updraft::cli {

struct FlightOptions {
  std::string igc;
  std::string model;  ///< neuron checkpoint; empty = train one first (quick preset)
  std::string learned_model;  ///< the learned detector; empty = train one (deploy/experiments/learned.textproto)
  /// km/h:m/s x 3; empty = the one the log's own glides give (flightlog::read_flight).
  std::string polar;
  std::string out_dir;
  bool plots = true;
  double confirm_s = 0.0;  ///< every method's detection::DetectorOptions::confirm_s
  std::string settings;    ///< a settings file (experiment/detector_settings.h); empty: each method's defaults
};
int run_flight(const FlightOptions& options);

struct ReplayOptions {
  std::string igc;
  double speed = 1.0;  ///< log seconds per wall second; 0 = as fast as possible
  std::string aircraft_id;  ///< default: the log's competition id, else its file name
  std::optional<int> domain;
  std::string qos;
  std::string security;  ///< PKI folder: read (replay: write) under DDS-Security
  /// Also write what is published into this MCAP file: the flight states as CDR, and the
  /// fixes as foxglove.LocationFix, stamped with the log's own times.
  std::string mcap;
};
int run_replay(const ReplayOptions& options);

}  // namespace updraft::cli
