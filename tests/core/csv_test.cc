// SPDX-License-Identifier: MIT
// CsvWriter -> CsvTable round trips (numbers survive to the digits asked
// for) and the reader's errors (file:line and column named).
#include "core/csv.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "core/error.h"
#include "core/units.h"
#include "tests/testutil/testutil.h"

namespace irtrack {
namespace {

using ::testing::HasSubstr;

template <typename F>
std::string InputErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "did not throw InputError";
  return "";
}

TEST(CsvWriter, RoundTripIsExactAtSeventeenDigits) {
  const std::vector<double> values = {0.0,     -0.0,    1.0 / 3.0, 6378137.123456789,
                                      1e-300,  -2.5e17, kPi,       std::nextafter(1.0, 2.0)};
  CsvWriter csv({"i", "x", "name"});
  for (size_t i = 0; i < values.size(); ++i) {
    csv.Add(static_cast<long long>(i)).Add(values[i], 17).Add("row" + std::to_string(i));
    csv.EndRow();
  }
  const CsvTable table = CsvTable::Parse(csv.text(), "mem.csv");
  ASSERT_EQ(table.rows(), values.size());
  EXPECT_EQ(table.header(), (std::vector<std::string>{"i", "x", "name"}));
  for (size_t i = 0; i < values.size(); ++i) {
    EXPECT_EQ(table.Integer(i, table.Column("i")), static_cast<long long>(i));
    EXPECT_EQ(table.Number(i, table.Column("x")), values[i]);  // bit-exact
    EXPECT_EQ(table.Text(i, table.Column("name")), "row" + std::to_string(i));
  }
}

TEST(CsvWriter, DefaultTwelveDigitsRoundToHalfAUnitOfTheTwelfthDigit) {
  // %.12g keeps 12 significant digits: relative error <= 0.5e-11.
  CsvWriter csv({"x"});
  const double x = 1234.56789012345678;
  csv.Add(x).EndRow();
  const CsvTable table = CsvTable::Parse(csv.text(), "mem.csv");
  EXPECT_NEAR(table.Number(0, 0), x, 5e-12 * x);
  EXPECT_NE(table.Number(0, 0), x);  // and it does round (17 digits are needed for exactness)
}

TEST(CsvWriter, NanIsWrittenAndReadOnlyWhereAllowed) {
  CsvWriter csv({"u_px"});
  csv.Add(std::nan("")).EndRow();
  EXPECT_EQ(csv.text(), "u_px\nnan\n");
  const CsvTable table = CsvTable::Parse(csv.text(), "track.csv");
  EXPECT_TRUE(std::isnan(table.Number(0, 0, /*allow_nan=*/true)));
  EXPECT_THAT(InputErrorOf([&] { table.Number(0, 0); }),
              HasSubstr("track.csv:2: column 'u_px': expected a finite number, got 'nan'"));
}

TEST(CsvWriter, WrongFieldCountIsAProgrammingError) {
  CsvWriter csv({"a", "b"});
  csv.Add(1.0);
  EXPECT_THROW(csv.EndRow(), std::logic_error);
}

TEST(CsvTable, ToleratesCrLfSpacesAndBlankLines) {
  const CsvTable table = CsvTable::Parse("a, b\r\n1 , 2\r\n\r\n3,4\n", "win.csv");
  ASSERT_EQ(table.rows(), 2u);
  EXPECT_EQ(table.Column("b"), 1u);
  EXPECT_EQ(table.Number(1, table.Column("b")), 4.0);
}

TEST(CsvTable, ErrorsNameFileLineAndColumn) {
  EXPECT_THAT(InputErrorOf([] { CsvTable::Parse("a,b\n1,2\n3\n", "t.csv"); }),
              HasSubstr("t.csv:3: expected 2 fields, got 1"));
  EXPECT_THAT(InputErrorOf([] { CsvTable::Parse("", "empty.csv"); }),
              HasSubstr("empty.csv: empty CSV file"));
  const CsvTable table = CsvTable::Parse("a,b\n1,x\n2.5,inf\n", "t.csv");
  EXPECT_THAT(InputErrorOf([&] { table.Column("c"); }), HasSubstr("t.csv: missing column 'c'"));
  EXPECT_FALSE(table.HasColumn("c"));
  EXPECT_THAT(InputErrorOf([&] { table.Number(0, 1); }),
              HasSubstr("t.csv:2: column 'b': expected a finite number, got 'x'"));
  EXPECT_THAT(InputErrorOf([&] { table.Number(1, 1); }),
              HasSubstr("t.csv:3: column 'b': expected a finite number, got 'inf'"));
  EXPECT_THAT(InputErrorOf([&] { table.Integer(1, 0); }),
              HasSubstr("t.csv:3: column 'a': expected a whole number, got '2.5'"));
  EXPECT_THAT(InputErrorOf([&] { CsvTable::Parse("a\n1e3x\n", "t.csv").Number(0, 0); }),
              HasSubstr("got '1e3x'"));
}

TEST(CsvTable, ReadsFilesAndNamesAMissingOne) {
  const testutil::TempDir dir;
  const auto path = dir.path() / "t.csv";
  std::ofstream(path) << "t_s,x_m\n0.5,7\n";
  const CsvTable table = CsvTable::Read(path);
  EXPECT_EQ(table.name(), path.string());
  EXPECT_EQ(table.Number(0, table.Column("x_m")), 7.0);
  EXPECT_THAT(InputErrorOf([&] { CsvTable::Read(dir.path() / "missing.csv"); }),
              HasSubstr("missing.csv"));
}

}  // namespace
}  // namespace irtrack
