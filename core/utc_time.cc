// SPDX-License-Identifier: MIT
#include "core/utc_time.h"

#include <cmath>
#include <cstdio>
#include <regex>

#include "core/error.h"

namespace irtrack {

namespace {

// Days since 1970-01-01 of a proleptic Gregorian date, and back (the
// algorithms of Howard Hinnant's "chrono-compatible low-level date
// algorithms", written out here for a 64-bit day count).
std::int64_t DaysFromCivil(std::int64_t y, int m, int d) {
  y -= m <= 2;
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const std::int64_t yoe = y - era * 400;
  const std::int64_t doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const std::int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

void CivilFromDays(std::int64_t z, std::int64_t* y, int* m, int* d) {
  z += 719468;
  const std::int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const std::int64_t doe = z - era * 146097;
  const std::int64_t yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const std::int64_t doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const std::int64_t mp = (5 * doy + 2) / 153;
  *d = static_cast<int>(doy - (153 * mp + 2) / 5 + 1);
  *m = static_cast<int>(mp < 10 ? mp + 3 : mp - 9);
  *y = yoe + era * 400 + (*m <= 2);
}

bool IsLeap(std::int64_t y) { return (y % 4 == 0 && y % 100 != 0) || y % 400 == 0; }

std::int64_t FloorDiv(std::int64_t a, std::int64_t b) { return a / b - ((a % b != 0) && ((a < 0) != (b < 0))); }

}  // namespace

UtcTime UtcTime::Plus(double dt_s) const {
  const double whole = std::floor(fraction + dt_s);
  UtcTime t;
  t.seconds = seconds + static_cast<std::int64_t>(whole);
  t.fraction = fraction + dt_s - whole;
  if (t.fraction >= 1.0) {  // rounding of fraction + dt_s - whole
    t.fraction -= 1.0;
    ++t.seconds;
  }
  return t;
}

double UtcTime::Mjd() const {
  // MJD 40587 is 1970-01-01.
  return 40587.0 + (static_cast<double>(seconds) + fraction) / 86400.0;
}

std::string UtcTime::Iso(int decimals) const {
  IRTRACK_CHECK(decimals >= 0 && decimals <= 9) << "decimals " << decimals;
  const double scale = std::pow(10.0, decimals);
  std::int64_t s = seconds;
  auto ticks = static_cast<std::int64_t>(std::llround(fraction * scale));
  if (ticks >= static_cast<std::int64_t>(scale)) {  // 59.9999996 -> the next second
    ticks -= static_cast<std::int64_t>(scale);
    ++s;
  }
  const std::int64_t days = FloorDiv(s, 86400);
  const std::int64_t in_day = s - days * 86400;
  std::int64_t y = 0;
  int m = 0, d = 0;
  CivilFromDays(days, &y, &m, &d);
  char text[64];
  const int hh = static_cast<int>(in_day / 3600), mm = static_cast<int>(in_day / 60 % 60),
            ss = static_cast<int>(in_day % 60);
  if (decimals == 0) {
    std::snprintf(text, sizeof(text), "%04lld-%02d-%02dT%02d:%02d:%02dZ", static_cast<long long>(y), m, d, hh, mm,
                  ss);
  } else {
    std::snprintf(text, sizeof(text), "%04lld-%02d-%02dT%02d:%02d:%02d.%0*lldZ", static_cast<long long>(y), m, d,
                  hh, mm, ss, decimals, static_cast<long long>(ticks));
  }
  return text;
}

namespace {

// The instant of `text`, or why it is not one (`why` set, t unspecified).
UtcTime Parse(const std::string& text, std::string* why) {
  static const std::regex kIso(R"(^(\d{4})-(\d{2})-(\d{2})T(\d{2}):(\d{2}):(\d{2})(\.\d{1,9})?(Z|\+00:00)$)");
  std::smatch m;
  UtcTime t;
  const auto fail = [&](const std::string& reason) {
    *why = "'" + text + "' " + reason + " (expected UTC as YYYY-MM-DDTHH:MM:SS[.fff]Z, e.g. 2030-01-01T00:00:00Z)";
    return t;
  };
  if (!std::regex_match(text, m, kIso)) return fail("is not an ISO-8601 UTC time");
  const std::int64_t y = std::stoll(m[1]);
  const int mo = std::stoi(m[2]), d = std::stoi(m[3]), hh = std::stoi(m[4]), mi = std::stoi(m[5]),
            ss = std::stoi(m[6]);
  static const int kDays[] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  if (mo < 1 || mo > 12) return fail("has no month " + std::to_string(mo));
  const int month_days = kDays[mo - 1] + (mo == 2 && IsLeap(y) ? 1 : 0);
  if (d < 1 || d > month_days) return fail("has no day " + std::to_string(d) + " in that month");
  if (hh > 23 || mi > 59 || ss > 59) return fail("has no such time of day (a leap second 60 is not supported)");
  t.seconds = DaysFromCivil(y, mo, d) * 86400 + hh * 3600 + mi * 60 + ss;
  t.fraction = m[7].matched ? std::stod("0" + m[7].str()) : 0.0;
  why->clear();
  return t;
}

}  // namespace

std::string UtcParseError(const std::string& text) {
  std::string why;
  Parse(text, &why);
  return why;
}

UtcTime ParseUtc(const std::string& text, const std::string& what) {
  std::string why;
  const UtcTime t = Parse(text, &why);
  if (!why.empty()) throw ConfigError(what + ": " + why);
  return t;
}

}  // namespace irtrack
