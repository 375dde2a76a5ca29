// SPDX-License-Identifier: MIT
// ConfigReader: every error is one line naming file:line, the full key path
// and what was expected; typos, NaN and inf are errors, not defaults.
#include "core/config_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/error.h"
#include "tests/testutil/testutil.h"

namespace irtrack {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// A small scenario-like file; line numbers matter to the tests below.
constexpr const char* kText =
    "schema_version: 1\n"                    // line 1
    "vehicle:\n"                             // line 2
    "  launch_mass_kg: 18000.0\n"            // line 3
    "  burn_time_s: 80\n"                    // line 4
    "  name: demo\n"                         // line 5
    "satellites:\n"                          // line 6
    "  - id: sat1\n"                         // line 7
    "    camera:\n"                          // line 8
    "      width_px: 1280\n"                 // line 9
    "      fov_deg: [2.0, 1.6]\n"            // line 10
    "      fov_dgr: 3\n"                     // line 11
    "  - id: sat2\n"                         // line 12
    "    camera:\n"                          // line 13
    "      width_px: 1280.5\n"               // line 14
    "      fov_deg: [2.0, -1.6]\n"           // line 15
    "      rate_hz: .nan\n"                  // line 16
    "      gain: .inf\n"                     // line 17
    "      flag: maybe\n";                   // line 18

// Runs `f`, expects a ConfigError and returns its message.
template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw something other than ConfigError: " << e.what();
    return "";
  }
  ADD_FAILURE() << "did not throw";
  return "";
}

ConfigReader Root() { return ConfigReader::FromString(kText, "demo.yaml"); }

TEST(ConfigReader, ReadsValuesOfEveryType) {
  const ConfigReader root = Root();
  EXPECT_EQ(root.Integer("schema_version", 1, 1), 1);
  const ConfigReader vehicle = root.Map("vehicle");
  EXPECT_DOUBLE_EQ(vehicle.Number("launch_mass_kg", 1.0, 1e7), 18000.0);
  EXPECT_DOUBLE_EQ(vehicle.Number("burn_time_s", 0.0, 100.0), 80.0);  // an int is a number
  EXPECT_EQ(vehicle.String("name"), "demo");
  EXPECT_EQ(vehicle.Choice("name", {"x", "demo"}), "demo");
  EXPECT_DOUBLE_EQ(vehicle.NumberOr("absent_s", 2.5, 0.0, 10.0), 2.5);
  EXPECT_EQ(vehicle.StringOr("absent", "fallback"), "fallback");
  EXPECT_TRUE(vehicle.BoolOr("absent", true));
  const std::vector<ConfigReader> sats = root.MapList("satellites");
  ASSERT_EQ(sats.size(), 2u);
  EXPECT_EQ(sats[1].path(), "satellites[1]");
  const ConfigReader camera = sats[0].Map("camera");
  EXPECT_EQ(camera.path(), "satellites[0].camera");
  EXPECT_EQ(camera.Integer("width_px", 1, 100000), 1280);
  EXPECT_EQ(camera.Numbers("fov_deg", 2, 0.0, 179.0), (std::vector<double>{2.0, 1.6}));
  EXPECT_FALSE(camera.OptionalMap("pointing").has_value());
}

TEST(ConfigReader, MissingKeyNamesFileLineAndPath) {
  const ConfigReader camera = Root().MapList("satellites")[0].Map("camera");
  const std::string msg = ErrorOf([&] { camera.Number("frame_rate_hz", 0.0, 100.0); });
  // The line is that of the map that lacks the key (its first key, line 9).
  EXPECT_THAT(msg, HasSubstr("demo.yaml:9: satellites[0].camera.frame_rate_hz"));
  EXPECT_THAT(msg, HasSubstr("required but missing"));
}

TEST(ConfigReader, UnknownKeyIsAnErrorAtItsLine) {
  const ConfigReader camera = Root().MapList("satellites")[0].Map("camera");
  camera.Integer("width_px", 1, 100000);
  camera.Numbers("fov_deg", 2, 0.0, 179.0);
  const std::string msg = ErrorOf([&] { camera.RejectUnknownKeys(); });
  EXPECT_THAT(msg, HasSubstr("demo.yaml:11: satellites[0].camera.fov_dgr: unknown key"));
  // The message lists the keys that are known, so the typo is obvious.
  EXPECT_THAT(msg, HasSubstr("fov_deg"));
}

TEST(ConfigReader, AllKeysReadPassesRejectUnknownKeys) {
  const ConfigReader vehicle = Root().Map("vehicle");
  vehicle.Number("launch_mass_kg", 1.0, 1e7);
  vehicle.Number("burn_time_s", 0.0, 100.0);
  vehicle.String("name");
  EXPECT_NO_THROW(vehicle.RejectUnknownKeys());
}

TEST(ConfigReader, WrongTypeNamesTheValue) {
  const ConfigReader root = Root();
  const std::string not_a_number = ErrorOf([&] { root.Map("vehicle").Number("name", 0.0, 1.0); });
  EXPECT_THAT(not_a_number, HasSubstr("demo.yaml:5: vehicle.name: must be a number, got 'demo'"));
  const std::string not_whole = ErrorOf(
      [&] { root.MapList("satellites")[1].Map("camera").Integer("width_px", 1, 100000); });
  EXPECT_THAT(not_whole, HasSubstr("demo.yaml:14: satellites[1].camera.width_px: must be a whole "
                                   "number, got '1280.5'"));
  const std::string not_bool =
      ErrorOf([&] { root.MapList("satellites")[1].Map("camera").Bool("flag"); });
  EXPECT_THAT(not_bool, HasSubstr("demo.yaml:18: satellites[1].camera.flag: must be true or false"));
  const std::string not_map = ErrorOf([&] { root.Map("schema_version"); });
  EXPECT_THAT(not_map, HasSubstr("demo.yaml:1: schema_version: must be a map"));
  const std::string not_list = ErrorOf([&] { root.Map("vehicle").Numbers("name", 2, 0, 1); });
  EXPECT_THAT(not_list, HasSubstr("vehicle.name: must be a list of 2 numbers"));
  const std::string wrong_size =
      ErrorOf([&] { root.MapList("satellites")[0].Map("camera").Numbers("fov_deg", 3, 0, 1); });
  EXPECT_THAT(wrong_size, HasSubstr("satellites[0].camera.fov_deg: must be a list of 3 numbers"));
  const std::string not_choice =
      ErrorOf([&] { root.Map("vehicle").Choice("name", {"look_at", "pan_tilt"}); });
  EXPECT_THAT(not_choice, HasSubstr("must be one of {look_at, pan_tilt}, got 'demo'"));
}

TEST(ConfigReader, OutOfRangeNamesRangeAndValue) {
  const ConfigReader root = Root();
  const std::string msg =
      ErrorOf([&] { root.Map("vehicle").Number("launch_mass_kg", 1.0, 1000.0); });
  EXPECT_EQ(msg, "demo.yaml:3: vehicle.launch_mass_kg: must be in [1, 1000], got 18000.0");
  // A list element carries its index in the key path.
  const std::string element =
      ErrorOf([&] { root.MapList("satellites")[1].Map("camera").Numbers("fov_deg", 2, 1e-4, 179); });
  EXPECT_THAT(element, HasSubstr("demo.yaml:15: satellites[1].camera.fov_deg[1]: must be in "
                                 "[0.0001, 179], got -1.6"));
  const std::string integer = ErrorOf([&] { root.Integer("schema_version", 2, 3); });
  EXPECT_THAT(integer, HasSubstr("demo.yaml:1: schema_version: must be in [2, 3], got 1"));
}

TEST(ConfigReader, NanAndInfAreRejectedEvenWithInfiniteBounds) {
  const ConfigReader camera = Root().MapList("satellites")[1].Map("camera");
  const double inf = std::numeric_limits<double>::infinity();
  const std::string nan_msg = ErrorOf([&] { camera.Number("rate_hz", -inf, inf); });
  EXPECT_THAT(nan_msg, HasSubstr("demo.yaml:16: satellites[1].camera.rate_hz: must be in"));
  EXPECT_THAT(nan_msg, HasSubstr("got .nan"));
  const std::string inf_msg = ErrorOf([&] { camera.Number("gain", -inf, inf); });
  EXPECT_THAT(inf_msg, HasSubstr("demo.yaml:17: satellites[1].camera.gain: must be in"));
  EXPECT_THAT(inf_msg, HasSubstr("got .inf"));
}

TEST(ConfigReader, MalformedYamlNamesItsLine) {
  const std::string msg = ErrorOf([] {
    ConfigReader::FromString("a: 1\nb: [1, 2\nc: 3\n", "bad.yaml");
  });
  EXPECT_THAT(msg, HasSubstr("bad.yaml:"));
  EXPECT_THAT(msg, HasSubstr("malformed YAML"));
  // yaml-cpp reports the unclosed flow sequence where it gives up (line 3,
  // the first line that cannot continue it); the line must be in the file.
  const int line = std::stoi(msg.substr(std::string("bad.yaml:").size()));
  EXPECT_GE(line, 2);
  EXPECT_LE(line, 4);
  const std::string tab = ErrorOf([] { ConfigReader::FromString("a: 1\n\tb: 2\n", "tab.yaml"); });
  EXPECT_THAT(tab, HasSubstr("tab.yaml:2: malformed YAML"));
}

TEST(ConfigReader, TopLevelMustBeAMap) {
  EXPECT_THAT(ErrorOf([] { ConfigReader::FromString("", "empty.yaml"); }),
              HasSubstr("empty.yaml: expected a YAML map"));
  EXPECT_THAT(ErrorOf([] { ConfigReader::FromString("- 1\n- 2\n", "list.yaml"); }),
              HasSubstr("list.yaml: expected a YAML map"));
}

TEST(ConfigReader, MissingFileNamesTheFile) {
  const testutil::TempDir dir;
  const std::string path = (dir.path() / "nope.yaml").string();
  const std::string msg = ErrorOf([&] { ConfigReader::FromFile(path); });
  EXPECT_THAT(msg, HasSubstr(path));
  EXPECT_THAT(msg, HasSubstr("no such file"));
  // A directory is not a readable scenario either.
  EXPECT_THAT(ErrorOf([&] { ConfigReader::FromFile(dir.path().string()); }),
              HasSubstr(dir.path().string()));
}

TEST(ConfigReader, FromFileReportsTheFileName) {
  const testutil::TempDir dir;
  const std::string path = (dir.path() / "s.yaml").string();
  std::ofstream(path) << "x: 1\ny: nope\n";
  const ConfigReader root = ConfigReader::FromFile(path);
  EXPECT_EQ(root.file(), path);
  EXPECT_THAT(ErrorOf([&] { root.Number("y", 0, 1); }), HasSubstr(path + ":2: y: must be a number"));
}

TEST(ConfigReader, EveryMessageIsOneLine) {
  const ConfigReader root = Root();
  const ConfigReader camera = root.MapList("satellites")[0].Map("camera");
  camera.Integer("width_px", 1, 100000);
  for (const std::string& msg :
       {ErrorOf([&] { camera.RejectUnknownKeys(); }),
        ErrorOf([&] { root.Map("vehicle").Number("launch_mass_kg", 1.0, 10.0); }),
        ErrorOf([] { ConfigReader::FromString("a: [\n", "x.yaml"); })}) {
    EXPECT_THAT(msg, Not(HasSubstr("\n"))) << msg;
  }
}

TEST(ConfigReader, FailAtAKeyThatExistsUsesItsLine) {
  const ConfigReader vehicle = Root().Map("vehicle");
  EXPECT_EQ(ErrorOf([&] { vehicle.Fail("burn_time_s", "must exceed the kick"); }),
            "demo.yaml:4: vehicle.burn_time_s: must exceed the kick");
}

TEST(ConfigReader, DuplicateKeysAreErrorsNamingBothLines) {
  EXPECT_EQ(ErrorOf([] { ConfigReader::FromString("a: 1\nb: 2\na: 3\n", "d.yaml"); }),
            "d.yaml:3: a: duplicate key (first given at line 1; remove one of them)");
  // In a nested map and in a map inside a list.
  EXPECT_EQ(ErrorOf([] {
              ConfigReader::FromString("cameras:\n  - id: s1\n    frame_rate_hz: 10\n    frame_rate_hz: 20\n",
                                       "d.yaml");
            }),
            "d.yaml:4: cameras[0].frame_rate_hz: duplicate key (first given at line 3; remove one of them)");
  EXPECT_EQ(ErrorOf([] { ConfigReader::FromString("launch:\n  lat_deg: 1\nlaunch:\n  lat_deg: 2\n", "d.yaml"); }),
            "d.yaml:3: launch: duplicate key (first given at line 1; remove one of them)");
  // The same key in different maps is fine.
  EXPECT_NO_THROW(ConfigReader::FromString("a: {x: 1}\nb: {x: 2}\n", "d.yaml"));
}

TEST(ConfigReader, AMisspeltKeyIsNamed) {
  const ConfigReader camera = ConfigReader::FromString("fov_dgr: 1.6\nwidth_px: 1280\n", "c.yaml");
  // Asked for the right key: the misspelling is named with its line.
  EXPECT_EQ(ErrorOf([&] { camera.Number("fov_deg", 0.01, 30); }),
            "c.yaml:1: fov_deg: is required but missing; 'fov_dgr' at line 1 looks like a misspelling of it");
  // An unknown key gets the nearest known one.
  const ConfigReader optional = ConfigReader::FromString("widht_px: 1280\n", "c.yaml");
  optional.IntegerOr("width_px", 640, 1, 100000);
  optional.IntegerOr("height_px", 480, 1, 100000);
  EXPECT_THAT(ErrorOf([&] { optional.RejectUnknownKeys(); }),
              HasSubstr("c.yaml:1: widht_px: unknown key; did you mean 'width_px'?"));
  // Nothing near: no guess.
  const ConfigReader far = ConfigReader::FromString("colour: red\n", "c.yaml");
  far.IntegerOr("width_px", 640, 1, 100000);
  EXPECT_THAT(ErrorOf([&] { far.RejectUnknownKeys(); }), Not(HasSubstr("did you mean")));
}

TEST(FormatNumber, ShortestReadableForm) {
  EXPECT_EQ(FormatNumber(45.0), "45");
  EXPECT_EQ(FormatNumber(0.01), "0.01");
  EXPECT_EQ(FormatNumber(1e-9), "1e-09");
}

}  // namespace
}  // namespace irtrack
