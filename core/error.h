// SPDX-License-Identifier: MIT
// Error types shared by every module.
//
// Bad input (YAML, files, out-of-range values) throws ConfigError or
// InputError; both derive from irtrack::Error so the CLI can catch them in one
// place. A broken invariant (a programming error) throws std::logic_error via
// IRTRACK_CHECK, with file and line, so tests can catch it (never abort()).
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace irtrack {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A configuration file or option is wrong: the message names file:line, the
// key path and the expected range. The CLI exits with code 2.
class ConfigError : public Error {
 public:
  using Error::Error;
};

// An input file (image, CSV, dataset) is missing, corrupt or inconsistent.
class InputError : public Error {
 public:
  using Error::Error;
};

// A stage could not produce a usable result (no convergence, degenerate
// geometry, too few observations). The CLI exits with code 1.
class RuntimeFailure : public Error {
 public:
  using Error::Error;
};

namespace internal {

// Collects a message with operator<< and throws std::logic_error when it goes
// out of scope. Used only through IRTRACK_CHECK.
class CheckFailure {
 public:
  CheckFailure(const char* file, int line, const char* condition) {
    stream_ << file << ":" << line << ": check failed: " << condition << " ";
  }
  CheckFailure(const CheckFailure&) = delete;
  CheckFailure& operator=(const CheckFailure&) = delete;
  [[noreturn]] ~CheckFailure() noexcept(false) { throw std::logic_error(stream_.str()); }
  template <typename T>
  CheckFailure& operator<<(const T& value) {
    stream_ << value;
    return *this;
  }

 private:
  std::ostringstream stream_;
};

}  // namespace internal
}  // namespace irtrack

// IRTRACK_CHECK(cond) << "context";  throws std::logic_error if cond is false.
#define IRTRACK_CHECK(condition) \
  if (condition) {               \
  } else                         \
    ::irtrack::internal::CheckFailure(__FILE__, __LINE__, #condition)
