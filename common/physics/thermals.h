#pragma once
/// Thermal fields for live flight: several updrafts that drift with the wind, after one of
/// three models.
///  - Allen (2006, NASA TM-2006-214382): radius and strength from the height z against the
///    convective layer depth z_i and the convective velocity scale w*, a bell-shaped
///    profile, a downdraft ring in the upper half of the layer and an environmental sink
///    that keeps the field's mass balance. Shape convention: we use the form of Allen's
///    released MATLAB code, w_s = 1 / (1 + (k1 |r/r2 + k3|)^k2) + k4 r/r2, where the
///    report's text prints |k1 r/r2 + k3|^k2; implementations differ on this.
///  - Gaussian (ArduPilot's soaring simulator style): w = W exp(-(r/R)^2).
///  - Gedeon (1988): w = W exp(-(r/R)^2) (1 - (r/R)^2), sinking outside r = R.
/// Any model's updrafts may be columns (the default) or sources of bubbles: each then lifts
/// only a band of height that rises from the ground to z_i and starts again, once a period
/// (its own phase); and each may have a twin, a second updraft close beside it.
/// Positions in metres east (x) and north (y), height above ground z, time in seconds.

#include <cstdint>
#include <vector>

namespace updraft::physics {

enum class ThermalModel { kAllen, kGaussian, kGedeon };

/// One updraft at time 0. For Allen, strength and radius are gains on the model's mean
/// (1 = average updraft); for Gaussian and Gedeon they are W (m/s) and R (m).
struct Updraft {
  double x_m = 0.0;
  double y_m = 0.0;
  double strength = 1.0;
  double radius = 1.0;
  double phase_s = 0.0;  ///< bubbles: how far into its period the updraft is at time 0
};

struct ThermalFieldConfig {
  ThermalModel model = ThermalModel::kAllen;
  double convective_velocity_m_s = 2.5;  ///< w* (Allen)
  double layer_depth_m = 1400.0;         ///< z_i (Allen)
  double area_m2 = 4.0e7;                ///< area the updrafts share (Allen's sink balance)
  bool environmental_sink = true;        ///< Allen: sink between updrafts
  double wind_east_m_s = 0.0;            ///< the field drifts with this wind
  double wind_north_m_s = 0.0;
  /// Bubbles, not columns, where > 0: every this often an updraft's lift rises through the
  /// layer in a band bubble_depth_m deep (a cos^2 in height), from the ground to z_i.
  double bubble_period_s = 0.0;
  double bubble_depth_m = 400.0;
  /// random(): each updraft with a twin this many of its radii away (0 = none), 0.5 ... 1
  /// times as strong, in a random direction.
  double twin_spacing_radii = 0.0;
};

class ThermalField {
 public:
  /// Throws std::invalid_argument on a non-physical configuration (z_i, area or w* not
  /// positive, or updrafts whose mean area exceeds the field's for Allen).
  ThermalField(ThermalFieldConfig config, std::vector<Updraft> updrafts);

  /// `count` updrafts placed uniformly in the square |x|, |y| <= half_width_m, gains drawn
  /// uniformly in [0.7, 1.3] (Allen) or W in [1, 4] m/s and R in [50, 150] m, bubble phases
  /// uniformly over the period, and their twins where the config asks; the same seed gives
  /// the same field.
  static ThermalField random(const ThermalFieldConfig& config, std::size_t count, double half_width_m,
                             std::uint64_t seed);

  /// Vertical air velocity (m/s, positive up) at a point and time.
  double vertical_m_s(double x_m, double y_m, double z_m, double t_s) const;

  /// What an updraft looks like at height z and time t: centre, core radius (Allen: its
  /// outer radius r2; Gaussian, Gedeon: R) and the vertical air velocity at the centre.
  struct View {
    double x_m, y_m, radius_m, peak_m_s;
  };
  std::vector<View> views(double z_m, double t_s) const;

  /// Centre of updraft i at time t (it drifts with the wind).
  Updraft at_time(std::size_t i, double t_s) const;
  std::size_t size() const { return updrafts_.size(); }
  const ThermalFieldConfig& config() const { return config_; }

  /// Allen's outer radius r2 (m) and centre velocity (m/s) of an average updraft at z.
  double allen_outer_radius_m(double z_m) const;
  double allen_centre_velocity_m_s(double z_m) const;

 private:
  double allen(double x_m, double y_m, double z_m, double t_s) const;
  /// 1 for columns; for bubbles, how much of updraft i's lift is at height z at time t.
  double bubble(const Updraft& u, double z_m, double t_s) const;

  ThermalFieldConfig config_;
  std::vector<Updraft> updrafts_;
};

}  // namespace updraft::physics
