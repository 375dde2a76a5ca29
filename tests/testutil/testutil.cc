// SPDX-License-Identifier: MIT
#include "tests/testutil/testutil.h"

#include <unistd.h>

#include <atomic>
#include <cstdlib>

namespace irtrack::testutil {

std::string SourcePath(const std::string& relative) {
  const char* env = std::getenv("IRTRACK_SOURCE_DIR");
  const std::string root = env != nullptr ? env : IRTRACK_SOURCE_DIR;
  return root + "/" + relative;
}

std::string DataPath(const std::string& relative) { return SourcePath("data/" + relative); }

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  path_ = std::filesystem::temp_directory_path() /
          ("irtrack_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace irtrack::testutil
