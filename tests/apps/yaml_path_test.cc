// SPDX-License-Identifier: MIT
#include "apps/yaml_path.h"

#include <gtest/gtest.h>

#include "core/config_reader.h"
#include "core/error.h"

namespace irtrack::apps {
namespace {

const char* kDoc = R"(scenario: {name: x, seed: 7}
satellites:
  - id: a
    longitude_deg: 4.0
    camera: {frame_rate_hz: 10.0, fov_deg: [2.0, 1.6]}
  - id: b
    longitude_deg: 0.0
    camera: {frame_rate_hz: 10.0, fov_deg: [2.0, 1.6]}
grid: [[1, 2], [3, 4]]
render:
  psf_sigma_px: 0.7
)";

std::string ErrorOf(YAML::Node root, const std::string& path, const std::string& value) {
  try {
    SetYamlScalar(root, YamlPath::Parse(path), value, "f.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(YamlPath, ParsesKeysIndicesAndEvery) {
  const YamlPath p = YamlPath::Parse("satellites[1].camera.fov_deg[0]");
  ASSERT_EQ(p.steps().size(), 3u);
  EXPECT_EQ(p.steps()[0].key, "satellites");
  EXPECT_EQ(p.steps()[0].indices, std::vector<long long>({1}));
  EXPECT_EQ(p.steps()[1].key, "camera");
  EXPECT_TRUE(p.steps()[1].indices.empty());
  EXPECT_EQ(p.steps()[2].indices, std::vector<long long>({0}));
  const YamlPath every = YamlPath::Parse("grid[*][1]");
  EXPECT_EQ(every.steps()[0].indices, std::vector<long long>({YamlPathStep::kEvery, 1}));
  EXPECT_EQ(every.text(), "grid[*][1]");
}

TEST(YamlPath, RejectsBadSyntax) {
  for (const char* bad : {"", ".a", "a.", "a..b", "a[", "a[]", "a[-1]", "a[x]", "a b", "a]", "a[1]b"}) {
    EXPECT_THROW(YamlPath::Parse(bad), ConfigError) << bad;
  }
}

TEST(SetYamlScalar, SetsOneElement) {
  YAML::Node root = YAML::Load(kDoc);
  EXPECT_EQ(SetYamlScalar(root, YamlPath::Parse("satellites[0].longitude_deg"), "10", "f.yaml"), 1);
  EXPECT_EQ(root["satellites"][0]["longitude_deg"].as<double>(), 10.0);
  EXPECT_EQ(root["satellites"][1]["longitude_deg"].as<double>(), 0.0);
  EXPECT_EQ(SetYamlScalar(root, YamlPath::Parse("render.psf_sigma_px"), "1.5", "f.yaml"), 1);
  EXPECT_EQ(root["render"]["psf_sigma_px"].as<double>(), 1.5);
  EXPECT_EQ(SetYamlScalar(root, YamlPath::Parse("satellites[1].camera.fov_deg[1]"), "0.8", "f.yaml"), 1);
  EXPECT_EQ(root["satellites"][1]["camera"]["fov_deg"][1].as<double>(), 0.8);
}

TEST(SetYamlScalar, EverySetsAllElements) {
  YAML::Node root = YAML::Load(kDoc);
  EXPECT_EQ(SetYamlScalar(root, YamlPath::Parse("satellites[*].camera.frame_rate_hz"), "5", "f.yaml"), 2);
  EXPECT_EQ(root["satellites"][0]["camera"]["frame_rate_hz"].as<double>(), 5.0);
  EXPECT_EQ(root["satellites"][1]["camera"]["frame_rate_hz"].as<double>(), 5.0);
  EXPECT_EQ(SetYamlScalar(root, YamlPath::Parse("grid[*][1]"), "9", "f.yaml"), 2);
  EXPECT_EQ(root["grid"][0][1].as<int>(), 9);
  EXPECT_EQ(root["grid"][1][1].as<int>(), 9);
  EXPECT_EQ(root["grid"][1][0].as<int>(), 3);
}

TEST(SetYamlScalar, MissingKeysAreErrorsNamingThePath) {
  YAML::Node root = YAML::Load(kDoc);
  const std::string before = YAML::Dump(root);
  EXPECT_NE(ErrorOf(root, "render.psf_sigma", "1").find("f.yaml: --vary render.psf_sigma: render.psf_sigma does not exist"),
            std::string::npos)
      << ErrorOf(root, "render.psf_sigma", "1");
  EXPECT_NE(ErrorOf(root, "satellites[2].longitude_deg", "1").find("satellites[2] does not exist (satellites has 2 elements)"),
            std::string::npos);
  EXPECT_NE(ErrorOf(root, "satelites[0].longitude_deg", "1").find("satelites does not exist"), std::string::npos);
  EXPECT_NE(ErrorOf(root, "render[0]", "1").find("render is a map, not a list"), std::string::npos);
  EXPECT_NE(ErrorOf(root, "render.psf_sigma_px.x", "1").find("render.psf_sigma_px is a scalar, not a map"),
            std::string::npos);
  EXPECT_NE(ErrorOf(root, "satellites[*].camera", "1").find("satellites[0].camera is a map; --vary replaces scalar"),
            std::string::npos);
  EXPECT_NE(ErrorOf(root, "satellites[*].camera.fov_deg", "1").find("is a list"), std::string::npos);
  // Nothing was created or changed by the failed calls.
  EXPECT_EQ(YAML::Dump(root), before);
}

TEST(SetYamlScalar, KeepsTheLineForLaterErrors) {
  // The replaced scalar keeps its mark: the parser's range error still names line 4.
  YAML::Node root = YAML::Load(kDoc);
  SetYamlScalar(root, YamlPath::Parse("satellites[0].longitude_deg"), "500", "f.yaml");
  const ConfigReader reader(root, "", "f.yaml (vary)");
  const std::vector<ConfigReader> sats = reader.MapList("satellites");
  try {
    sats[0].Number("longitude_deg", -180, 180);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("f.yaml (vary):4: satellites[0].longitude_deg"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace irtrack::apps
