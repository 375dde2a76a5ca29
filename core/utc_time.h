// SPDX-License-Identifier: MIT
// UTC instants as the scenario's epoch_utc gives them and as CCSDS and
// FITS files write them: ISO-8601 "YYYY-MM-DDTHH:MM:SS[.fff]Z".
//
// An instant is whole seconds since 1970-01-01T00:00:00 UTC plus a
// fraction, counted on the civil calendar with no leap seconds (POSIX time):
// the seconds after an epoch (t_s of every irtrack file) are added as if no
// leap second falls inside the flight, which lasts at most hours; one that
// does would shift the later UTC labels by 1 s.
#pragma once

#include <cstdint>
#include <string>

namespace irtrack {

struct UtcTime {
  std::int64_t seconds = 0;  // since 1970-01-01T00:00:00 UTC, no leap seconds
  double fraction = 0.0;     // [s] in [0, 1)

  // This instant plus `dt_s` seconds.
  UtcTime Plus(double dt_s) const;
  // Modified Julian Date (UTC).
  double Mjd() const;
  // "YYYY-MM-DDTHH:MM:SS.ffffffZ" with `decimals` digits of seconds (0-9).
  std::string Iso(int decimals = 6) const;
};

// Parses "YYYY-MM-DDTHH:MM:SS[.f...]Z" (a 'Z' or "+00:00" suffix; seconds
// 0-59). Throws ConfigError naming `what` (e.g. "scenario.epoch_utc") and
// the expected form otherwise.
UtcTime ParseUtc(const std::string& text, const std::string& what);
// Why `text` is not such a time ("" when it is), for readers that name the
// file and line themselves (ConfigReader::Fail).
std::string UtcParseError(const std::string& text);

}  // namespace irtrack
