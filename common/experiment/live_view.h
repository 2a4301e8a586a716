#pragma once
/// What a live view shows, built from the samples any subscriber of the domain sees: each
/// aircraft's latest position, verdict, network output and the air's truth there; the track
/// and the time series of the first few aircraft; the thermals' truth where the atmosphere
/// publishes it; a sweep's progress; the services present. Pure: samples in, a JSON
/// snapshot out (services/updraft/web.cpp pushes it to browsers).

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace updraft::experiment {

class LiveView {
 public:
  struct Options {
    std::size_t detailed_aircraft = 16;  ///< tracks and series kept for the first this many (by id)
    std::size_t track_points = 600;      ///< per detailed aircraft
    std::size_t series_points = 600;
  };
  struct Thermal {
    double x_m, y_m, radius_m, peak_m_s;
  };
  struct Progress {
    std::string sweep_id;
    std::uint32_t runs_done = 0, runs_total = 0, workers = 0;
    double runs_per_s = 0.0;
    bool complete = false;
    std::string waiting_for;
  };

  LiveView() : LiveView(Options{}) {}
  explicit LiveView(Options options) : options_(options) {}

  void on_state(const std::string& id, std::uint64_t time_us, double x_m, double y_m, double z_m);
  /// verdict: 0 sinking, 1 uncertain, 2 rising (detections.idl).
  void on_detection(const std::string& id, std::uint64_t measured_time_us, std::uint8_t verdict, double output);
  void on_air(const std::string& id, std::uint64_t time_us, double vertical_m_s);
  void on_thermals(std::uint64_t time_us, std::vector<Thermal> thermals);
  void on_progress(const Progress& p);
  void on_service(const std::string& role, const std::string& name, const std::string& instance, bool alive);

  /// Everything to draw. Grows with the aircraft (about 100 bytes each) and the detailed
  /// tracks, not with time.
  nlohmann::json snapshot() const;
  /// Changes with every sample taken in (a snapshot's freshness).
  std::uint64_t version() const { return version_; }

 private:
  struct Aircraft {
    std::uint64_t time_us = 0;
    double x_m = 0, y_m = 0, z_m = 0;
    std::optional<std::uint8_t> verdict;
    std::optional<double> output;
    std::optional<double> true_w_m_s;
    std::deque<std::array<double, 3>> track;   ///< x, y, verdict (-1 none yet)
    std::deque<std::array<double, 3>> series;  ///< t, output, true w
  };
  bool detailed(const std::string& id);

  Options options_;
  std::map<std::string, Aircraft> aircraft_;
  std::vector<std::string> detailed_ids_;
  std::uint64_t thermals_time_us_ = 0;
  std::vector<Thermal> thermals_;
  std::optional<Progress> progress_;
  std::map<std::string, nlohmann::json> services_;  ///< by instance
  std::uint64_t states_ = 0, detections_ = 0;
  std::uint64_t version_ = 0;
};

}  // namespace updraft::experiment
