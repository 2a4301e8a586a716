#pragma once
/// The sink polar from a log's own straight glides: in each stretch of straight flight the
/// sink (the altitude's fall) against the airspeed (logged, or the ground velocity less the
/// circles' wind), binned by airspeed; each bin's median (thermals and sink on the way pull a
/// glide's sink both ways) is fitted by the class's typical polar moved up or down: the narrow
/// band of speeds a paraglider flies fixes the polar's level, and the class lends it its shape. What the glides measure is the aircraft's sink plus the air's
/// typical motion between thermals, which is what a netto variometer should take as zero.

#include <string>
#include <vector>

#include "detection/aircraft_class.h"

namespace updraft::flightlog {

struct GlideSample {
  double airspeed_m_s = 0.0;
  double sink_m_s = 0.0;  ///< positive down
};

struct PolarFitOptions {
  double bin_m_s = 1.0;            ///< airspeed bins
  std::size_t min_bin_samples = 8;
  std::size_t min_samples = 40;    ///< in all; fewer: the class's polar
  double sample_spread_m_s = 0.6;  ///< a glide sample's scatter about the polar (for the offset's error)
  double max_offset_m_s = 0.4;     ///< how far a wing's polar may lie from its class's
};

struct PolarFit {
  bool estimated = false;         ///< false: the class's polar, for the reason in `note`
  detection::SinkPolar polar;
  std::size_t samples = 0;
  double min_airspeed_m_s = 0.0, max_airspeed_m_s = 0.0;  ///< of the bins used
  double offset_m_s = 0.0;     ///< the class's polar moved by this (positive: more sink)
  double offset_sd_m_s = 0.0;  ///< its standard error
  std::string note;               ///< one line
};

/// `samples` from straight glides; `prior` the class's profile.
PolarFit fit_polar(const std::vector<GlideSample>& samples, const detection::ClassProfile& prior,
                   const PolarFitOptions& options = {});

}  // namespace updraft::flightlog
