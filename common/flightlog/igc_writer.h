#pragma once
/// IGC files written as recorders write them (FAI "Technical Specification for IGC-approved
/// GNSS Flight Recorders"): an A record, H records (date, glider type, competition id, fix
/// accuracy), the I record declaring the B-record extensions, and one B record per fix
/// (time to the second, latitude and longitude to 0.001 minute, pressure and GNSS altitude to
/// the metre, the extensions as integers). What read_igc gives back from the text is the same
/// Flight, fix for fix (tested).

#include <string>
#include <utility>

#include "flightlog/igc.h"

namespace updraft::flightlog {

/// The extensions an LX Navigation recorder writes (as olsztyn.igc has them): FXA (fix
/// accuracy, m), TAS and GSP (km/h x 100), TRT (deg), VAT (m/s x 100, signed).
std::vector<Extension> lx_extensions(bool with_tas);

/// The text of `flight`: its date, glider type and competition id, its extensions and fixes
/// (extension values by code, written right-aligned, zero-padded, '-' first when negative).
/// Throws std::invalid_argument for a value that does not fit its field.
std::string igc_text(const Flight& flight);

/// Degrees as a B record holds them: whole degrees and thousandths of a minute (of |deg|).
std::pair<long, long> degrees_minutes(double deg);
/// Degrees as they read back from a B record igc_text wrote (what rounds to 0 is N or E).
double as_recorded_deg(double deg);

}  // namespace updraft::flightlog
