#pragma once
/// The local frame that logs, live views and simulated logs share: metres east and north of
/// an origin on the globe, flat earth (an equirectangular projection about the origin: under
/// 0.1 % of error within 100 km of it).

#include <cmath>

#include "util/units.h"

namespace updraft::physics {

inline constexpr double kEarthRadius_m = 6371000.0;  ///< the mean radius

struct LocalFrame {
  double origin_latitude_deg = 0.0;
  double origin_longitude_deg = 0.0;

  double east_m(double longitude_deg) const {
    return kEarthRadius_m * std::cos(deg_to_rad(origin_latitude_deg)) * deg_to_rad(longitude_deg - origin_longitude_deg);
  }
  double north_m(double latitude_deg) const { return kEarthRadius_m * deg_to_rad(latitude_deg - origin_latitude_deg); }
  double latitude_deg(double north_m) const { return origin_latitude_deg + rad_to_deg(north_m / kEarthRadius_m); }
  double longitude_deg(double east_m) const {
    return origin_longitude_deg + rad_to_deg(east_m / (kEarthRadius_m * std::cos(deg_to_rad(origin_latitude_deg))));
  }
};

}  // namespace updraft::physics
