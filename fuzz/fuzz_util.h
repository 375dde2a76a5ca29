// SPDX-License-Identifier: MIT
// Shared by the libFuzzer targets: the input written to a file the readers
// open by path, in a directory of this process.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"

namespace irtrack::fuzz {

// Runs a reader; a refusal (irtrack::Error) is what bad input should get.
// Anything else escapes to libFuzzer as a finding.
template <typename F>
void Refused(F&& read) {
  try {
    read();
  } catch (const irtrack::Error&) {
  }
}

inline std::filesystem::path Scratch(const std::string& name) {
  static const std::filesystem::path dir = [] {
    std::filesystem::path d = std::filesystem::temp_directory_path() / ("irtrack_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir / name;
}

inline std::filesystem::path WriteInput(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path path = Scratch(name);
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data),
                                                                 static_cast<std::streamsize>(size));
  return path;
}

}  // namespace irtrack::fuzz
