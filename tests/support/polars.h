#pragma once
/// Polars the detection tests share.

#include "detection/sink_polar.h"

namespace updraft::test {

/// ASK 21's published polar, as three points: 80 km/h 0.70 m/s, 100 km/h 0.82 m/s,
/// 140 km/h 1.60 m/s.
inline detection::SinkPolar ask21() {
  return detection::SinkPolar::from_points({{{80.0 / 3.6, 0.70}, {100.0 / 3.6, 0.82}, {140.0 / 3.6, 1.60}}});
}

}  // namespace updraft::test
