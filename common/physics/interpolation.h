#pragma once
/// Monotone piecewise-cubic interpolation (Fritsch-Carlson / PCHIP): no overshoot between
/// table points, so an interpolated polar never invents a CL or CD the table does not have.

#include <vector>

namespace updraft::physics {

class MonotoneCubic {
 public:
  MonotoneCubic() = default;
  /// x strictly increasing, same length as y, at least 2 points.
  MonotoneCubic(std::vector<double> x, std::vector<double> y);

  /// Value at x; x must lie in [front, back] (checked by the caller through min_x/max_x).
  double operator()(double x) const;
  double min_x() const { return x_.front(); }
  double max_x() const { return x_.back(); }

 private:
  std::vector<double> x_;
  std::vector<double> y_;
  std::vector<double> slope_;  // dy/dx at each knot
};

}  // namespace updraft::physics
