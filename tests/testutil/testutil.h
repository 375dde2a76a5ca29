// SPDX-License-Identifier: MIT
// Shared test helpers (namespace irtrack::testutil).
#pragma once

#include <gmock/gmock.h>

#include <Eigen/Core>
#include <filesystem>
#include <string>

namespace irtrack::testutil {

// Absolute path of a file in the source tree, e.g. DataPath("scenarios/paper.yaml")
// is <source>/data/scenarios/paper.yaml.
std::string SourcePath(const std::string& relative);
std::string DataPath(const std::string& relative);

// A fresh, empty directory under the system temp dir, removed by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// EXPECT_THAT(actual, EigenNear(expected, tol)): max-abs difference <= tol.
MATCHER_P2(EigenNear, expected, tol,
           "is within " + ::testing::PrintToString(tol) + " (max abs) of the expected matrix") {
  if (arg.rows() != expected.rows() || arg.cols() != expected.cols()) {
    *result_listener << "size differs";
    return false;
  }
  const double diff = (arg - expected).cwiseAbs().maxCoeff();
  *result_listener << "max abs difference " << diff;
  return diff <= tol;
}

}  // namespace irtrack::testutil
