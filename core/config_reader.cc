// SPDX-License-Identifier: MIT
#include "core/config_reader.h"

#include <Eigen/LU>
#include <algorithm>
#include <map>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace irtrack {

std::string FormatNumber(double x) {
  std::ostringstream out;
  out.precision(10);
  out << x;
  return out.str();
}

ConfigReader::ConfigReader(YAML::Node node, std::string path, std::string file)
    : node_(std::move(node)),
      path_(std::move(path)),
      file_(std::move(file)),
      read_keys_(std::make_shared<std::set<std::string>>()) {}

ConfigReader ConfigReader::FromFile(const std::string& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    throw ConfigError(file + ": cannot open: no such file");
  }
  std::ifstream in(file);
  if (!in) throw ConfigError(file + ": cannot open for reading");
  std::stringstream text;
  text << in.rdbuf();
  return FromString(text.str(), file);
}

size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

namespace {

// A typo of `key`: a few edits away, relative to its length.
bool LooksLike(const std::string& typo, const std::string& key) {
  const size_t d = EditDistance(typo, key);
  return d > 0 && d <= std::max<size_t>(1, std::min(typo.size(), key.size()) / 3);
}

std::string Join(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

// A key given twice in one map is an error (yaml-cpp keeps both and the
// first would silently win).
void RejectDuplicateKeys(const YAML::Node& node, const std::string& path, const std::string& file) {
  if (node.IsMap()) {
    std::map<std::string, int> seen;
    for (const auto& entry : node) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : std::string();
      const int line = entry.first.Mark().line + 1;
      const auto [at, fresh] = seen.emplace(key, line);
      if (!fresh) {
        throw ConfigError(file + ":" + std::to_string(line) + ": " + Join(path, key) +
                          ": duplicate key (first given at line " + std::to_string(at->second) +
                          "; remove one of them)");
      }
      RejectDuplicateKeys(entry.second, Join(path, key), file);
    }
  } else if (node.IsSequence()) {
    for (size_t i = 0; i < node.size(); ++i) {
      RejectDuplicateKeys(node[i], path + "[" + std::to_string(i) + "]", file);
    }
  }
}

}  // namespace

ConfigReader ConfigReader::FromString(const std::string& text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(file + ":" + std::to_string(e.mark.line + 1) +
                      ": malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) {
    throw ConfigError(file + ": expected a YAML map of keys at the top level");
  }
  RejectDuplicateKeys(root, "", file);
  return ConfigReader(root, "", file);
}

std::string ConfigReader::KeyPath(const std::string& key) const {
  if (path_.empty()) return key;
  if (key.empty()) return path_;
  return path_ + "." + key;
}

void ConfigReader::FailAt(const YAML::Node& at, const std::string& key,
                          const std::string& what) const {
  std::ostringstream msg;
  msg << file_;
  const YAML::Mark mark = at.Mark();
  if (mark.line >= 0) msg << ":" << mark.line + 1;
  msg << ": " << KeyPath(key) << ": " << what;
  throw ConfigError(msg.str());
}

void ConfigReader::Fail(const std::string& key, const std::string& what) const {
  const YAML::Node value = node_[key];
  FailAt(value ? value : node_, key, what);
}

bool ConfigReader::Has(const std::string& key) const {
  read_keys_->insert(key);
  return static_cast<bool>(node_[key]) && !node_[key].IsNull();
}

YAML::Node ConfigReader::Required(const std::string& key) const {
  read_keys_->insert(key);
  const YAML::Node value = node_[key];
  if (!value || value.IsNull()) {
    // A misspelling of it is the likely reason: name it.
    for (const auto& entry : node_) {
      const std::string given = entry.first.IsScalar() ? entry.first.Scalar() : std::string();
      if (read_keys_->count(given) == 0 && LooksLike(given, key)) {
        FailAt(entry.first, key,
               "is required but missing; '" + given + "' at line " + std::to_string(entry.first.Mark().line + 1) +
                   " looks like a misspelling of it");
      }
    }
    FailAt(node_, key, "is required but missing");
  }
  return value;
}

double ConfigReader::ToNumber(const YAML::Node& value, const std::string& key, double min,
                              double max) const {
  if (!value.IsScalar()) FailAt(value, key, "must be a number");
  double x = 0.0;
  try {
    x = value.as<double>();
  } catch (const YAML::Exception&) {
    FailAt(value, key, "must be a number, got '" + value.Scalar() + "'");
  }
  if (!(std::isfinite(x) && x >= min && x <= max)) {  // NaN and inf fail too.
    FailAt(value, key,
           "must be in [" + FormatNumber(min) + ", " + FormatNumber(max) + "], got " +
               value.Scalar());
  }
  return x;
}

double ConfigReader::Number(const std::string& key, double min, double max) const {
  return ToNumber(Required(key), key, min, max);
}

double ConfigReader::NumberOr(const std::string& key, double fallback, double min,
                              double max) const {
  return Has(key) ? Number(key, min, max) : fallback;
}

long long ConfigReader::Integer(const std::string& key, long long min, long long max) const {
  const YAML::Node value = Required(key);
  if (!value.IsScalar()) FailAt(value, key, "must be a whole number");
  long long x = 0;
  try {
    x = value.as<long long>();
  } catch (const YAML::Exception&) {
    FailAt(value, key, "must be a whole number, got '" + value.Scalar() + "'");
  }
  if (x < min || x > max) {
    FailAt(value, key,
           "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " +
               value.Scalar());
  }
  return x;
}

long long ConfigReader::IntegerOr(const std::string& key, long long fallback, long long min,
                                  long long max) const {
  return Has(key) ? Integer(key, min, max) : fallback;
}

bool ConfigReader::Bool(const std::string& key) const {
  const YAML::Node value = Required(key);
  try {
    if (value.IsScalar()) return value.as<bool>();
  } catch (const YAML::Exception&) {
  }
  FailAt(value, key, "must be true or false, got '" + value.Scalar() + "'");
}

bool ConfigReader::BoolOr(const std::string& key, bool fallback) const {
  return Has(key) ? Bool(key) : fallback;
}

std::string ConfigReader::String(const std::string& key) const {
  const YAML::Node value = Required(key);
  if (!value.IsScalar() || value.Scalar().empty()) {
    FailAt(value, key, "must be a non-empty string");
  }
  return value.Scalar();
}

std::string ConfigReader::StringOr(const std::string& key, const std::string& fallback) const {
  return Has(key) ? String(key) : fallback;
}

std::string ConfigReader::Choice(const std::string& key,
                                 const std::vector<std::string>& choices) const {
  const std::string value = String(key);
  for (const std::string& choice : choices) {
    if (value == choice) return value;
  }
  std::string list;
  for (const std::string& choice : choices) list += (list.empty() ? "" : ", ") + choice;
  FailAt(node_[key], key, "must be one of {" + list + "}, got '" + value + "'");
}

std::string ConfigReader::ChoiceOr(const std::string& key, const std::string& fallback,
                                   const std::vector<std::string>& choices) const {
  return Has(key) ? Choice(key, choices) : fallback;
}

std::vector<double> ConfigReader::Numbers(const std::string& key, int size, double min,
                                          double max) const {
  const YAML::Node value = Required(key);
  const std::string expected =
      size < 0 ? "a non-empty list of numbers" : "a list of " + std::to_string(size) + " numbers";
  if (!value.IsSequence() || value.size() == 0 ||
      (size >= 0 && value.size() != static_cast<size_t>(size))) {
    FailAt(value, key, "must be " + expected);
  }
  std::vector<double> out;
  for (size_t i = 0; i < value.size(); ++i) {
    out.push_back(ToNumber(value[i], key + "[" + std::to_string(i) + "]", min, max));
  }
  return out;
}

Eigen::Matrix3d ConfigReader::RotationMatrix(const std::string& key) const {
  const YAML::Node rows = Required(key);
  const std::string expected = "must be three rows of three numbers";
  if (!rows.IsSequence() || rows.size() != 3) FailAt(rows, key, expected);
  Eigen::Matrix3d m;
  for (size_t i = 0; i < 3; ++i) {
    if (!rows[i].IsSequence() || rows[i].size() != 3) FailAt(rows, key, expected);
    for (size_t j = 0; j < 3; ++j) {
      m(i, j) = ToNumber(rows[i][j], key + "[" + std::to_string(i) + "][" + std::to_string(j) + "]", -1.0 - 1e-9,
                         1.0 + 1e-9);
    }
  }
  if (!(m * m.transpose()).isIdentity(1e-9) || !(m.determinant() > 0.0)) {
    FailAt(rows, key, "must be a rotation matrix (orthonormal rows, determinant +1)");
  }
  return m;
}

ConfigReader ConfigReader::Map(const std::string& key) const {
  const YAML::Node value = Required(key);
  if (!value.IsMap()) FailAt(value, key, "must be a map of keys");
  return ConfigReader(value, KeyPath(key), file_);
}

std::optional<ConfigReader> ConfigReader::OptionalMap(const std::string& key) const {
  if (!Has(key)) return std::nullopt;
  return Map(key);
}

std::vector<ConfigReader> ConfigReader::MapList(const std::string& key) const {
  const YAML::Node value = Required(key);
  if (!value.IsSequence() || value.size() == 0) {
    FailAt(value, key, "must be a non-empty list");
  }
  std::vector<ConfigReader> out;
  for (size_t i = 0; i < value.size(); ++i) {
    const std::string item = key + "[" + std::to_string(i) + "]";
    if (!value[i].IsMap()) FailAt(value[i], item, "must be a map of keys");
    out.emplace_back(value[i], KeyPath(item), file_);
  }
  return out;
}

void ConfigReader::RejectUnknownKeys() const {
  for (const auto& entry : node_) {
    const std::string key = entry.first.Scalar();
    if (read_keys_->count(key) == 0) {
      std::string known, nearest;
      size_t best = std::string::npos;
      for (const std::string& k : *read_keys_) {
        known += (known.empty() ? "" : ", ") + k;
        const size_t d = EditDistance(key, k);
        if (LooksLike(key, k) && d < best) {
          best = d;
          nearest = k;
        }
      }
      FailAt(entry.first, key,
             "unknown key" + (nearest.empty() ? std::string() : "; did you mean '" + nearest + "'?") +
                 " (known here: " + known + ")");
    }
  }
}

}  // namespace irtrack
