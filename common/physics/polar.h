#pragma once
/// Aerodynamic polars: CL(alpha), CD(alpha) tables read from XFoil / XFLR5 text exports,
/// interpolated monotonically, and the finite-wing correction that turns an airfoil polar
/// into a wing polar.

#include <limits>
#include <string>
#include <vector>

#include "physics/interpolation.h"

namespace updraft::physics {

/// What a polar file describes.
enum class PolarKind {
  kAirfoil,  ///< 2-D section data (XFoil, XFLR5 foil analysis): needs a finite-wing correction
  kPlane,    ///< whole wing or plane (XFLR5 plane polar): CD already includes induced drag
};

/// Raw table as read from a file, angles in radians.
struct PolarTable {
  PolarKind kind = PolarKind::kAirfoil;
  std::string source;  ///< file path, for messages
  std::vector<double> alpha_rad;
  std::vector<double> lift_coefficient;
  std::vector<double> drag_coefficient;
};

/// Reads an XFoil or XFLR5 polar export. Columns are found by their header names (alpha,
/// CL, CD); other columns are ignored. Throws InputError naming the file and line on a
/// missing column, a non-numeric or non-finite cell, or alpha that does not increase.
PolarTable read_polar_file(const std::string& path);
/// Same, from text already in memory; `source` names it in messages.
PolarTable parse_polar_text(const std::string& text, const std::string& source);

/// Finite-wing correction of an airfoil polar by lifting-line theory (Prandtl, elliptic-like
/// loading with Oswald efficiency e): at the same CL the wing needs the extra induced angle
/// alpha_i = CL / (pi e AR) and has the extra induced drag CD_i = CL^2 / (pi e AR).
/// Aspect ratio AR = b^2 / S. Plane polars pass through unchanged.
PolarTable finite_wing(const PolarTable& airfoil, double aspect_ratio, double span_efficiency);

/// Interpolated polar of the aircraft: CL(alpha), CD(alpha).
class Polar {
 public:
  /// An empty polar covers no angle.
  Polar() = default;
  /// `table` must have alpha strictly increasing (read_polar_file guarantees it).
  explicit Polar(const PolarTable& table, double parasite_drag_coefficient = 0.0);

  double lift_coefficient(double alpha_rad) const { return cl_(alpha_rad); }
  double drag_coefficient(double alpha_rad) const { return cd_(alpha_rad) + parasite_drag_; }
  double min_alpha_rad() const { return table_.alpha_rad.empty() ? kNoAngle : cl_.min_x(); }
  double max_alpha_rad() const { return table_.alpha_rad.empty() ? kNoAngle : cl_.max_x(); }
  /// False for NaN and for an empty polar (NaN bounds compare false).
  bool covers(double alpha_rad) const { return alpha_rad >= min_alpha_rad() && alpha_rad <= max_alpha_rad(); }
  const PolarTable& table() const { return table_; }

 private:
  static constexpr double kNoAngle = std::numeric_limits<double>::quiet_NaN();
  PolarTable table_;
  MonotoneCubic cl_;
  MonotoneCubic cd_;
  double parasite_drag_ = 0.0;
};

}  // namespace updraft::physics
