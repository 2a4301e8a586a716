#include "physics/polar.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "util/error.h"
#include "util/text_file.h"
#include "util/units.h"

namespace updraft::physics {
namespace {

std::vector<std::string> split_ws(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string token; in >> token;) out.push_back(token);
  return out;
}

/// Header column names; XFLR5 writes two-word names ("Top Xtr", "Bot Xtr") that we join so
/// that token positions match data columns up to and including the ones we need.
std::vector<std::string> header_names(const std::vector<std::string>& tokens) {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    if ((tokens[i] == "Top" || tokens[i] == "Bot") && i + 1 < tokens.size() && tokens[i + 1] == "Xtr") {
      names.push_back(tokens[i] + "_Xtr");
      ++i;
    } else {
      names.push_back(tokens[i]);
    }
  }
  return names;
}

int find_column(const std::vector<std::string>& names, const std::string& wanted) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == wanted) return static_cast<int>(i);
  }
  return -1;
}

bool is_rule_line(const std::vector<std::string>& tokens) {
  for (const auto& t : tokens) {
    if (t.find_first_not_of('-') != std::string::npos) return false;
  }
  return !tokens.empty();
}

double parse_cell(const std::string& cell, const std::string& source, int line_no, const char* column) {
  errno = 0;
  char* end = nullptr;
  const double value = std::strtod(cell.c_str(), &end);
  if (end == cell.c_str() || *end != '\0' || errno == ERANGE) {
    throw InputError(fmt::format("{}:{}: column {}: '{}' is not a number", source, line_no, column, cell));
  }
  if (!std::isfinite(value)) {
    throw InputError(fmt::format("{}:{}: column {}: '{}' is not a finite number", source, line_no, column, cell));
  }
  return value;
}

}  // namespace

PolarTable parse_polar_text(const std::string& text, const std::string& source) {
  PolarTable table;
  table.source = source;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  int col_alpha = -1;
  int col_cl = -1;
  int col_cd = -1;
  bool header_seen = false;
  double last_alpha_deg = 0.0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto tokens = split_ws(line);
    if (tokens.empty()) continue;
    if (!header_seen) {
      if (tokens[0] != "alpha") continue;
      const auto names = header_names(tokens);
      col_alpha = 0;
      col_cl = find_column(names, "CL");
      col_cd = find_column(names, "CD");
      for (auto [col, name] : {std::pair{col_cl, "CL"}, std::pair{col_cd, "CD"}}) {
        if (col < 0) {
          throw InputError(fmt::format("{}:{}: header has no column '{}' (need alpha, CL, CD)", source, line_no, name));
        }
      }
      // XFLR5 plane polars carry induced and viscous drag columns and a sideslip column.
      const bool plane = find_column(names, "CDi") >= 0 || find_column(names, "Beta") >= 0;
      table.kind = plane ? PolarKind::kPlane : PolarKind::kAirfoil;
      header_seen = true;
      continue;
    }
    if (is_rule_line(tokens)) continue;
    const int needed = std::max({col_alpha, col_cl, col_cd}) + 1;
    if (static_cast<int>(tokens.size()) < needed) {
      throw InputError(fmt::format("{}:{}: row has {} columns, need at least {} (alpha, CL, CD)", source,
                                   line_no, tokens.size(), needed));
    }
    const double alpha_deg = parse_cell(tokens[col_alpha], source, line_no, "alpha");
    const double cl = parse_cell(tokens[col_cl], source, line_no, "CL");
    const double cd = parse_cell(tokens[col_cd], source, line_no, "CD");
    if (!table.alpha_rad.empty() && !(alpha_deg > last_alpha_deg)) {
      throw InputError(fmt::format("{}:{}: alpha {} does not increase (previous row {}); rows must be sorted by alpha",
                                   source, line_no, tokens[col_alpha], last_alpha_deg));
    }
    if (cd <= 0.0) {
      throw InputError(fmt::format("{}:{}: column CD: {} must be > 0", source, line_no, tokens[col_cd]));
    }
    last_alpha_deg = alpha_deg;
    table.alpha_rad.push_back(deg_to_rad(alpha_deg));
    table.lift_coefficient.push_back(cl);
    table.drag_coefficient.push_back(cd);
  }
  if (!header_seen) {
    throw InputError(fmt::format("{}: no header line starting with 'alpha' (need columns alpha, CL, CD)", source));
  }
  if (table.alpha_rad.size() < 3) {
    throw InputError(fmt::format("{}: {} data rows, need at least 3", source, table.alpha_rad.size()));
  }
  return table;
}

PolarTable read_polar_file(const std::string& path) { return parse_polar_text(read_text_file(path, "polar file"), path); }

PolarTable finite_wing(const PolarTable& airfoil, double aspect_ratio, double span_efficiency) {
  if (airfoil.kind == PolarKind::kPlane) return airfoil;
  PolarTable wing = airfoil;
  wing.kind = PolarKind::kPlane;
  const double k = 1.0 / (M_PI * span_efficiency * aspect_ratio);
  for (std::size_t i = 0; i < wing.alpha_rad.size(); ++i) {
    const double cl = airfoil.lift_coefficient[i];
    wing.alpha_rad[i] = airfoil.alpha_rad[i] + k * cl;
    wing.drag_coefficient[i] = airfoil.drag_coefficient[i] + k * cl * cl;
    if (i > 0 && !(wing.alpha_rad[i] > wing.alpha_rad[i - 1])) {
      throw InputError(fmt::format(
          "{}: finite-wing correction (AR {:.2f}, e {:.2f}) makes wing alpha non-increasing near section alpha "
          "{:.2f} deg (CL drops too fast); use a larger aspect ratio or trim the polar",
          airfoil.source, aspect_ratio, span_efficiency, rad_to_deg(airfoil.alpha_rad[i])));
    }
  }
  return wing;
}

Polar::Polar(const PolarTable& table, double parasite_drag_coefficient)
    : table_(table),
      cl_(table.alpha_rad, table.lift_coefficient),
      cd_(table.alpha_rad, table.drag_coefficient),
      parasite_drag_(parasite_drag_coefficient) {}

}  // namespace updraft::physics
