// SPDX-License-Identifier: MIT
// Checked access to a YAML configuration file.
//
// A ConfigReader is a view of one YAML map together with its key path
// ("satellites[1].camera") and file name. Every accessor checks presence,
// type and range (NaN and inf always fail) and throws ConfigError with a
// one-line message of the form
//
//   paper.yaml:14: satellites[1].camera.fov_deg: must be in [0.01, 30], got 45
//
// Each reader remembers which keys were read; RejectUnknownKeys() turns
// every other key (a typo such as "fov_dgr") into an error instead of a
// silent default. Physical quantities are read with Number(); only algorithm
// settings should use the *Or() variants with a documented default.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>

#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace irtrack {

class ConfigReader {
 public:
  ConfigReader(YAML::Node node, std::string path, std::string file);

  // Parses a file. Throws ConfigError naming the file if it is missing,
  // unreadable, malformed or not a map at the top level.
  static ConfigReader FromFile(const std::string& file);
  // Parses YAML text; `file` names it in errors.
  static ConfigReader FromString(const std::string& text, const std::string& file);

  bool Has(const std::string& key) const;

  // Required finite number in [min, max].
  double Number(const std::string& key, double min, double max) const;
  double NumberOr(const std::string& key, double fallback, double min, double max) const;
  // Required whole number in [min, max].
  long long Integer(const std::string& key, long long min, long long max) const;
  long long IntegerOr(const std::string& key, long long fallback, long long min,
                      long long max) const;
  bool Bool(const std::string& key) const;
  bool BoolOr(const std::string& key, bool fallback) const;
  std::string String(const std::string& key) const;
  std::string StringOr(const std::string& key, const std::string& fallback) const;
  // A string that must be one of `choices`.
  std::string Choice(const std::string& key, const std::vector<std::string>& choices) const;
  std::string ChoiceOr(const std::string& key, const std::string& fallback,
                       const std::vector<std::string>& choices) const;
  // A list of exactly `size` numbers (size < 0: any non-empty length), each in [min, max].
  std::vector<double> Numbers(const std::string& key, int size, double min, double max) const;
  // Three rows of three numbers forming a rotation matrix (orthonormal rows
  // to 1e-9, determinant +1), e.g. cameras.yaml's cam_from_ecef.
  Eigen::Matrix3d RotationMatrix(const std::string& key) const;

  // Nested map; required.
  ConfigReader Map(const std::string& key) const;
  std::optional<ConfigReader> OptionalMap(const std::string& key) const;
  // A non-empty list of maps, each a reader with path "key[i]".
  std::vector<ConfigReader> MapList(const std::string& key) const;

  // Throws ConfigError for the first key of this map that no accessor read.
  void RejectUnknownKeys() const;

  // Throws ConfigError at `key` (which need not exist) with `what`.
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const;

  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }
  const YAML::Node& node() const { return node_; }

 private:
  YAML::Node Required(const std::string& key) const;
  std::string KeyPath(const std::string& key) const;
  [[noreturn]] void FailAt(const YAML::Node& at, const std::string& key,
                           const std::string& what) const;
  double ToNumber(const YAML::Node& value, const std::string& key, double min,
                  double max) const;

  YAML::Node node_;
  std::string path_;  // e.g. "satellites[1].camera"; empty at the top level
  std::string file_;
  std::shared_ptr<std::set<std::string>> read_keys_;
};

// Levenshtein distance, for "did you mean" hints.
size_t EditDistance(const std::string& a, const std::string& b);

// Formats a number for messages without trailing noise (45, 0.01, 1e-09).
std::string FormatNumber(double x);

}  // namespace irtrack
