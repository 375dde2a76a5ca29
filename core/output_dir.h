// SPDX-License-Identifier: MIT
// All-or-nothing output directories.
//
// A StagingDir writes into "<final>.partial-<pid>" beside the final path and
// renames it to the final path in Commit(). If the program throws or is
// interrupted before Commit(), the destructor removes the staging directory
// and any parent directories the constructor had to create (a killed process
// leaves only a *.partial-* directory, which never looks complete). The final
// path must not exist unless `overwrite` is set.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace irtrack {

class StagingDir {
 public:
  // Throws InputError if `final_dir` exists (and !overwrite), its parent
  // cannot be created, or the staging directory cannot be written.
  explicit StagingDir(const std::filesystem::path& final_dir, bool overwrite = false);
  ~StagingDir();
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;

  // Where to write now.
  const std::filesystem::path& path() const { return staging_; }
  const std::filesystem::path& final_path() const { return final_; }
  // Renames the staging directory to the final path.
  void Commit();

 private:
  std::filesystem::path final_;
  std::filesystem::path staging_;
  std::filesystem::path created_parent_;  // outermost parent we created; empty if none
  bool overwrite_ = false;
  bool committed_ = false;
};

// Writes `text` to `path` through a temporary file and a rename, so a reader
// never sees half a file. Throws InputError naming the path on failure.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& text);

// Writes bytes to `path` directly (for files inside a StagingDir, which is
// renamed as a whole). Throws InputError naming the path on failure.
void WriteFile(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size);

// Reads a whole file; throws InputError naming the path if it cannot.
std::string ReadFile(const std::filesystem::path& path);

}  // namespace irtrack
