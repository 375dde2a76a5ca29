// SPDX-License-Identifier: MIT
// Minimal CSV reading and writing for irtrack's own tables (comma separated,
// one header line, no quoting: every field irtrack writes is a number or a
// bare identifier).
#pragma once

#include <filesystem>
#include <string>
#include <unordered_map>
#include <vector>

namespace irtrack {

// A table read from a CSV file. Column access by name; errors name the file,
// the line and the column.
class CsvTable {
 public:
  // Throws InputError if the file is missing, empty, or a row has the wrong
  // number of fields.
  static CsvTable Read(const std::filesystem::path& path);
  static CsvTable Parse(const std::string& text, const std::string& name);

  size_t rows() const { return rows_.size(); }
  bool HasColumn(const std::string& column) const { return index_.count(column) > 0; }
  // Throws InputError naming the file and column when it is absent.
  size_t Column(const std::string& column) const;
  const std::string& Text(size_t row, size_t column) const { return rows_[row][column]; }
  // Parses a finite number (or "nan" where allow_nan); the error names file:line and column.
  double Number(size_t row, size_t column, bool allow_nan = false) const;
  long long Integer(size_t row, size_t column) const;
  const std::vector<std::string>& header() const { return header_; }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  std::vector<std::string> header_;
  std::unordered_map<std::string, size_t> index_;
  std::vector<std::vector<std::string>> rows_;
};

// Builds CSV text row by row. Numbers are written with enough digits to
// round-trip (%.17g is not needed for reports; `digits` sets %.{digits}g).
class CsvWriter {
 public:
  explicit CsvWriter(const std::vector<std::string>& header);
  CsvWriter& Add(double value, int digits = 12);
  CsvWriter& Add(long long value);
  CsvWriter& Add(int value) { return Add(static_cast<long long>(value)); }
  CsvWriter& Add(const std::string& value);
  CsvWriter& Add(const char* value) { return Add(std::string(value)); }
  // Ends the row; checks the field count against the header.
  void EndRow();
  const std::string& text() const { return text_; }

 private:
  void Separator();
  size_t columns_;
  size_t fields_in_row_ = 0;
  std::string text_;
};

}  // namespace irtrack
