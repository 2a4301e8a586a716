#pragma once
/// A test aircraft with numbers easy to work by hand: CL 0.5 and CD 0.025 everywhere on
/// -5 ... 5 deg (K = 20), m = 1 kg, S = 0.5 m^2, c = 0.2 m, b = 2 m.

#include "physics/glide.h"
#include "util/units.h"

namespace updraft::test {

inline physics::Aircraft k20_aircraft() {
  physics::PolarTable t;
  t.kind = physics::PolarKind::kPlane;
  t.alpha_rad = {deg_to_rad(-5), 0.0, deg_to_rad(5)};
  t.lift_coefficient = {0.5, 0.5, 0.5};
  t.drag_coefficient = {0.025, 0.025, 0.025};
  return physics::Aircraft{"k20", 1.0, 0.5, 0.2, 2.0, 0.0, physics::Polar(t)};
}

}  // namespace updraft::test
