#pragma once
/// What a recorder's B-record extensions mean, found from the fixes themselves: the same code
/// means different units on different recorders (Syride's VAT is in 0.1 m/s, an LX recorder's
/// in 0.01 m/s; Syride's TAS has three digits of km/h, LX's five of 0.01 km/h), so no unit is
/// trusted because of its name. Each extension is compared with what the fixes say of the same
/// quantity (a vario with the altitude's slope, a speed with the ground speed, a track with
/// the track over ground), and the scale among the plausible ones that fits is taken; one that
/// fits none is dropped, with a note.

#include <string>
#include <vector>

namespace updraft::flightlog {

enum class Quantity { kAirspeed, kGroundSpeed, kVerticalSpeed, kTrack };

/// The extensions this reader uses and what each measures: TAS (true airspeed), GSP (ground
/// speed), VAT (total-energy vario), VAR (plain vario), TRT (true track).
bool quantity_of(const std::string& code, Quantity* quantity);

/// One extension's calibration.
struct ExtensionUnit {
  std::string code;
  Quantity quantity = Quantity::kVerticalSpeed;
  bool used = false;
  double si_per_count = 0.0;  ///< m/s or rad per count, where used
  std::string unit;           ///< "0.1 m/s", "km/h", "0.01 km/h", "deg"
  double fit = 0.0;           ///< the reference against the extension read in that unit (1 = exact)
  double correlation = 0.0;   ///< of the reference and the extension (speeds and varios)
  std::size_t samples = 0;
  std::string note;           ///< one line: what was found, or why it was dropped
};

/// Pairs of (the extension's raw count, the reference in SI) at the same fixes.
struct Pairs {
  std::vector<double> raw;
  std::vector<double> reference;
};

/// Calibrates a speed or vario extension: the scale s (SI per count) among the candidates
/// whose slope fits the pairs best, when it fits within the quantity's tolerance. A vario is
/// fitted by least squares through the origin (the reference's noise does not bias it); an
/// airspeed by the ratio of medians (the wind comes and goes between it and the ground speed);
/// a ground speed by least squares. `file` names the log in the note.
ExtensionUnit calibrate(const std::string& code, Quantity quantity, const Pairs& pairs, const std::string& file);

/// A track extension against the track over ground from the positions (radians): used in
/// degrees when the median of their difference is under 15 deg.
ExtensionUnit calibrate_track(const std::string& code, const Pairs& pairs_deg_rad, const std::string& file);

}  // namespace updraft::flightlog
