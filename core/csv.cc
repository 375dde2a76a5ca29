// SPDX-License-Identifier: MIT
#include "core/csv.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/error.h"
#include "core/output_dir.h"

namespace irtrack {

namespace {

std::vector<std::string> SplitLine(const std::string& line) {
  std::vector<std::string> fields;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    std::string field = line.substr(start, comma == std::string::npos ? std::string::npos
                                                                       : comma - start);
    while (!field.empty() && (field.back() == '\r' || field.back() == ' ')) field.pop_back();
    while (!field.empty() && field.front() == ' ') field.erase(field.begin());
    fields.push_back(std::move(field));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return fields;
}

}  // namespace

CsvTable CsvTable::Read(const std::filesystem::path& path) {
  return Parse(ReadFile(path), path.string());
}

CsvTable CsvTable::Parse(const std::string& text, const std::string& name) {
  CsvTable table;
  table.name_ = name;
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line == "\r") continue;
    std::vector<std::string> fields = SplitLine(line);
    if (table.header_.empty()) {
      table.header_ = fields;
      for (size_t i = 0; i < fields.size(); ++i) table.index_[fields[i]] = i;
      continue;
    }
    if (fields.size() != table.header_.size()) {
      throw InputError(name + ":" + std::to_string(line_number) + ": expected " +
                       std::to_string(table.header_.size()) + " fields, got " +
                       std::to_string(fields.size()));
    }
    table.rows_.push_back(std::move(fields));
  }
  if (table.header_.empty()) throw InputError(name + ": empty CSV file (no header line)");
  return table;
}

size_t CsvTable::Column(const std::string& column) const {
  const auto it = index_.find(column);
  if (it == index_.end()) throw InputError(name_ + ": missing column '" + column + "'");
  return it->second;
}

double CsvTable::Number(size_t row, size_t column, bool allow_nan) const {
  const std::string& text = rows_[row][column];
  // Header is line 1 and blank lines are skipped, so row+2 is right for
  // files irtrack writes.
  const std::string where =
      name_ + ":" + std::to_string(row + 2) + ": column '" + header_[column] + "'";
  if (allow_nan && (text == "nan" || text == "NaN" || text.empty())) return std::nan("");
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
    throw InputError(where + ": expected a finite number, got '" + text + "'");
  }
  return value;
}

long long CsvTable::Integer(size_t row, size_t column) const {
  const std::string& text = rows_[row][column];
  long long value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) {
    throw InputError(name_ + ":" + std::to_string(row + 2) + ": column '" + header_[column] +
                     "': expected a whole number, got '" + text + "'");
  }
  return value;
}

CsvWriter::CsvWriter(const std::vector<std::string>& header) : columns_(header.size()) {
  for (const std::string& column : header) Add(column);
  EndRow();
}

void CsvWriter::Separator() {
  if (fields_in_row_++ > 0) text_ += ',';
}

CsvWriter& CsvWriter::Add(double value, int digits) {
  Separator();
  if (std::isnan(value)) {
    text_ += "nan";
    return *this;
  }
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*g", digits, value);
  text_ += buffer;
  return *this;
}

CsvWriter& CsvWriter::Add(long long value) {
  Separator();
  text_ += std::to_string(value);
  return *this;
}

CsvWriter& CsvWriter::Add(const std::string& value) {
  Separator();
  text_ += value;
  return *this;
}

void CsvWriter::EndRow() {
  IRTRACK_CHECK(fields_in_row_ == columns_)
      << "CSV row has " << fields_in_row_ << " fields, header has " << columns_;
  text_ += '\n';
  fields_in_row_ = 0;
}

}  // namespace irtrack
