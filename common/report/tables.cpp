#include "report/tables.h"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <stdexcept>

#include "util/subprocess.h"

namespace updraft::report {

std::string cell(double v, const char* format) { return std::isfinite(v) ? fmt::format(fmt::runtime(format), v) : "–"; }

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json interval_json(const simulation::Interval& i) {
  return {{"value", number_or_null(i.value)}, {"lo", number_or_null(i.lo)}, {"hi", number_or_null(i.hi)}};
}

const char* yes_no(bool b) { return b ? "yes" : "no"; }

MarkdownTable::MarkdownTable(std::vector<std::string> header, std::string align)
    : header_(std::move(header)), align_(std::move(align)) {
  if (!align_.empty() && align_.size() != header_.size())
    throw std::invalid_argument("MarkdownTable: one alignment letter per column");
}

MarkdownTable& MarkdownTable::row(std::vector<std::string> cells) {
  if (cells.size() != header_.size())
    throw std::invalid_argument(fmt::format("MarkdownTable: a row of {} cells under {} columns", cells.size(), header_.size()));
  rows_.push_back(std::move(cells));
  return *this;
}

std::string MarkdownTable::str() const {
  auto escaped = [](const std::string& c) {
    std::string out;
    for (char ch : c) {
      if (ch == '|') out += '\\';
      out += ch == '\n' ? ' ' : ch;
    }
    return out;
  };
  std::string s = "|";
  for (const auto& h : header_) s += " " + escaped(h) + " |";
  s += "\n|";
  for (std::size_t i = 0; i < header_.size(); ++i) {
    const char a = align_.empty() ? 'l' : align_[i];
    s += a == 'r' ? "---:|" : a == 'c' ? ":---:|" : "---|";
  }
  s += "\n";
  for (const auto& r : rows_) {
    s += "|";
    for (const auto& c : r) s += " " + escaped(c) + " |";
    s += "\n";
  }
  return s;
}

namespace {
std::string csv_field(const std::string& f) {
  if (f.find_first_of(",\"\n\r") == std::string::npos) return f;
  std::string out = "\"";
  for (char c : f) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}
}  // namespace

CsvWriter::CsvWriter(const std::string& path, const std::vector<std::string>& header)
    : path_(path), out_(path, std::ios::trunc), columns_(header.size()) {
  if (!out_) throw std::runtime_error(fmt::format("{}: cannot create", path));
  row(header);
}

CsvWriter& CsvWriter::row(const std::vector<std::string>& fields) {
  if (fields.size() != columns_)
    throw std::invalid_argument(fmt::format("{}: a row of {} fields under {} columns", path_, fields.size(), columns_));
  for (std::size_t i = 0; i < fields.size(); ++i) out_ << (i ? "," : "") << csv_field(fields[i]);
  out_ << "\n";
  return *this;
}

void CsvWriter::close() {
  if (!out_.is_open()) return;
  out_.close();
  if (!out_) throw std::runtime_error(fmt::format("{}: write failed", path_));
}

CsvWriter::~CsvWriter() {
  if (out_.is_open()) out_.close();
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw std::runtime_error(fmt::format("{}: write failed", path));
}

void write_json(const std::string& path, const nlohmann::json& j) { write_text(path, j.dump(2) + "\n"); }

bool plot(const std::string& script, const std::vector<std::string>& args, const std::string& log_dir) {
  SpawnOptions o;
  o.output = SpawnOptions::Output::kLogFile;
  o.log_file = log_dir + "/plot.log";
  std::vector<std::string> argv{"/usr/bin/python3", std::string(UPDRAFT_SOURCE_DIR) + "/scripts/" + script};
  argv.insert(argv.end(), args.begin(), args.end());
  int rc = -1;
  try {
    rc = Subprocess(argv, o).wait(std::chrono::minutes(5));
  } catch (const std::exception& e) {
    spdlog::warn("the plot ({}) could not start: {}", script, e.what());
    return false;
  }
  if (rc != 0) {
    spdlog::warn("the plot ({}) failed; see {}", script, o.log_file);
    return false;
  }
  std::error_code ec;
  std::filesystem::remove(o.log_file, ec);
  return true;
}

}  // namespace updraft::report
