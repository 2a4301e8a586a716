#pragma once
/// The writers every report uses: Markdown tables, CSV files, JSON files, numbers that may
/// be missing, and the one launcher of the plotting scripts (scripts/plot_*.py).

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include "simulation/bootstrap.h"

namespace updraft::report {

/// A number formatted with `format` ("{:.1f}"), or "–" where it is missing (NaN, infinite).
std::string cell(double v, const char* format);
/// A number for JSON: the number, or null where it is missing.
nlohmann::json number_or_null(double v);
/// A bootstrap interval for JSON: {"value", "lo", "hi"}, each a number or null.
nlohmann::json interval_json(const simulation::Interval& i);
/// "yes" / "no".
const char* yes_no(bool b);

/// A Markdown table: its header, then rows of as many cells; `|` in a cell is escaped.
class MarkdownTable {
 public:
  /// `align`: one of "l", "r", "c" per column ("" = all left).
  explicit MarkdownTable(std::vector<std::string> header, std::string align = "");
  MarkdownTable& row(std::vector<std::string> cells);
  std::string str() const;
  std::size_t rows() const { return rows_.size(); }

 private:
  std::vector<std::string> header_;
  std::string align_;
  std::vector<std::vector<std::string>> rows_;
};

/// A CSV file (RFC 4180 quoting where a field needs it), written as rows come.
class CsvWriter {
 public:
  /// Throws std::runtime_error naming the file when it cannot be created.
  CsvWriter(const std::string& path, const std::vector<std::string>& header);
  CsvWriter& row(const std::vector<std::string>& fields);
  /// Flushes and checks; throws naming the file on a failed write.
  void close();
  ~CsvWriter();

 private:
  std::string path_;
  std::ofstream out_;
  std::size_t columns_;
};

/// Writes `j` (indented by 2) to `path`; throws naming the file on failure.
void write_json(const std::string& path, const nlohmann::json& j);
/// Writes text to `path`; throws naming the file on failure.
void write_text(const std::string& path, const std::string& text);

/// Runs scripts/<script> (Debian's /usr/bin/python3, which has matplotlib) on `args`,
/// logging into <log_dir>/plot.log (removed when it succeeds). False, with a warning that
/// names the log, when it fails: a report without its plot is still a report.
bool plot(const std::string& script, const std::vector<std::string>& args, const std::string& log_dir);

}  // namespace updraft::report
