#include "flightlog/evaluate.h"

#include <cmath>

namespace updraft::flightlog {

FlightEvaluation evaluate_flight(FlightReading reading, const detection::SinkPolar& polar, const std::string& polar_source,
                                 const std::vector<detection::DetectorOptions>& detectors,
                                 const ClimbOptions& climb_options, const RealFlightOptions& options) {
  FlightEvaluation e;
  e.reading = std::move(reading);
  e.polar = polar;
  e.polar_source = polar_source;
  const Track& track = e.reading.track;
  e.circling = circling_mask(track, climb_options);
  e.climbs = find_climbs(track, climb_options);
  // The sinking-air reference: netto averaged over a minute (centred), slower than any
  // detector's own filter, so it says what the air mass did, not what a detector saw.
  {
    detection::Kinematics k(polar);
    std::vector<double> raw;
    for (const auto& obs : track.observations) {
      const auto m = k.update(obs);
      raw.push_back(m ? m->netto_m_s : detection::kNotMeasured);
    }
    const auto& o = track.observations;
    std::size_t lo = 0, hi = 0, count = 0;
    double sum = 0.0;
    for (std::size_t i = 0; i < o.size(); ++i) {
      while (hi < o.size() && o[hi].t_s <= o[i].t_s + options.sinking_window_s / 2) {
        if (std::isfinite(raw[hi])) { sum += raw[hi]; ++count; }
        ++hi;
      }
      while (lo < hi && o[lo].t_s < o[i].t_s - options.sinking_window_s / 2) {
        if (std::isfinite(raw[lo])) { sum -= raw[lo]; --count; }
        ++lo;
      }
      e.netto_m_s.push_back(count ? sum / static_cast<double>(count) : detection::kNotMeasured);
    }
  }
  for (const auto& o : detectors) {
    auto d = detection::make_detector(o, polar);
    MethodRun r;
    r.method = detection::method_name(o.method);
    r.id = d->id();
    for (const auto& obs : track.observations) {
      if (const auto c = d->observe(obs)) {
        r.calls.push_back({obs.t_s, c->verdict});
        r.output.push_back(c->output);
      }
    }
    r.missing = d->missing_inputs();
    r.score = score_real_flight(track, e.climbs, e.circling, e.netto_m_s, r.calls, options);
    e.methods.push_back(std::move(r));
  }
  return e;
}

}  // namespace updraft::flightlog
