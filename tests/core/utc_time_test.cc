// SPDX-License-Identifier: MIT
#include "core/utc_time.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace irtrack {
namespace {

TEST(UtcTime, ParsesFormatsAndCounts) {
  const UtcTime t = ParseUtc("2030-01-01T00:00:00Z", "epoch");
  EXPECT_EQ(t.seconds, 1893456000);  // date -u -d 2030-01-01 +%s
  EXPECT_DOUBLE_EQ(t.Mjd(), 62502.0);
  EXPECT_EQ(t.Iso(0), "2030-01-01T00:00:00Z");
  EXPECT_EQ(t.Plus(86400.0 * 59 + 3661.25).Iso(3), "2030-03-01T01:01:01.250Z");  // 2030 is not a leap year
  EXPECT_EQ(ParseUtc("2028-02-29T23:59:59.5+00:00", "e").Plus(0.5).Iso(1), "2028-03-01T00:00:00.0Z");
  EXPECT_EQ(t.Plus(-0.25).Iso(2), "2029-12-31T23:59:59.75Z");
  EXPECT_EQ(ParseUtc("1969-12-31T23:59:59Z", "e").seconds, -1);
  EXPECT_EQ(t.Plus(0.9999999).Iso(3), "2030-01-01T00:00:01.000Z");  // rounding carries
}

TEST(UtcTime, RefusesWhatIsNotAUtcTime) {
  for (const char* bad : {"2030-01-01", "2030-01-01T00:00:00", "2030-13-01T00:00:00Z", "2029-02-29T00:00:00Z",
                          "2030-01-01T24:00:00Z", "2030-06-30T23:59:60Z", "2030-01-01T00:00:00+01:00", "soon"}) {
    EXPECT_FALSE(UtcParseError(bad).empty()) << bad;
    try {
      ParseUtc(bad, "scenario.epoch_utc");
      ADD_FAILURE() << bad;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("scenario.epoch_utc: '" + std::string(bad) + "'"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_EQ(UtcParseError("2030-01-01T00:00:00.123456789Z"), "");
}

}  // namespace
}  // namespace irtrack
