// SPDX-License-Identifier: MIT
#include "core/output_dir.h"

#include <unistd.h>

#include <fstream>
#include <sstream>

#include "core/error.h"

namespace irtrack {

namespace fs = std::filesystem;

StagingDir::StagingDir(const fs::path& final_dir, bool overwrite)
    : final_(final_dir), overwrite_(overwrite) {
  std::error_code ec;
  if (final_.empty()) throw InputError("output directory: empty path");
  if (fs::exists(final_, ec) && !overwrite_) {
    throw InputError(final_.string() +
                     ": output directory already exists (choose another --out or remove it)");
  }
  fs::path parent = fs::absolute(final_, ec).parent_path();
  // Remember the outermost missing ancestor so an uncommitted run can remove
  // what it created (and nothing else).
  for (fs::path p = parent; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    created_parent_ = p;
    if (p == p.parent_path()) break;
  }
  fs::create_directories(parent, ec);
  if (ec) throw InputError(parent.string() + ": cannot create directory: " + ec.message());
  staging_ = parent / (final_.filename().string() + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(staging_, ec);
  fs::create_directories(staging_, ec);
  if (ec) throw InputError(staging_.string() + ": cannot create directory: " + ec.message());
  // Probe writability now rather than after minutes of work.
  const fs::path probe = staging_ / ".write_test";
  {
    std::ofstream out(probe);
    if (!out) throw InputError(staging_.string() + ": directory is not writable");
  }
  fs::remove(probe, ec);
}

StagingDir::~StagingDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
    // fs::remove deletes only empty directories: anything another process
    // put there meanwhile is kept.
    if (!created_parent_.empty()) {
      for (fs::path p = staging_.parent_path(); fs::remove(p, ec); p = p.parent_path()) {
        if (p == created_parent_) break;
      }
    }
  }
}

void StagingDir::Commit() {
  std::error_code ec;
  if (overwrite_ && fs::exists(final_, ec)) fs::remove_all(final_, ec);
  fs::rename(staging_, final_, ec);
  if (ec) {
    throw InputError(final_.string() + ": cannot move the finished output into place: " +
                     ec.message());
  }
  committed_ = true;
}

namespace {

// Writes to `file`; errors name `path` (the file the caller asked for).
void WriteTo(const fs::path& file, const fs::path& path, const char* data, std::size_t size) {
  std::ofstream out(file, std::ios::binary);
  if (!out) throw InputError(path.string() + ": cannot open for writing");
  out.write(data, static_cast<std::streamsize>(size));
  out.flush();
  if (!out) throw InputError(path.string() + ": write failed (disk full?)");
}

}  // namespace

void WriteFile(const fs::path& path, const std::uint8_t* data, std::size_t size) {
  WriteTo(path, path, reinterpret_cast<const char*>(data), size);
}

void WriteFileAtomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp-" + std::to_string(::getpid());
  WriteTo(tmp, path, text.data(), text.size());
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw InputError(path.string() + ": cannot rename into place: " + ec.message());
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open for reading");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace irtrack
