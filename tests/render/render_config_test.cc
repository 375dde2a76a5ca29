// SPDX-License-Identifier: MIT
#include "render/render_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "tests/render/render_testing.h"

namespace irtrack::render {
namespace {

using rendertest::PaperTextWith;

RenderConfig ParseText(const std::string& text) {
  const ConfigReader root = ConfigReader::FromString(text, "paper.yaml");
  return ParseRenderConfig(root, sim::ParseScenario(root));
}

// The error message of parsing `text`, or "" if it parses.
std::string ErrorOf(const std::string& text) {
  try {
    ParseText(text);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ParseRenderConfig, ReadsTheReferenceScenario) {
  const RenderConfig c = rendertest::Paper().config;
  EXPECT_EQ(c.optics.psf_sigma_px, 0.7);
  EXPECT_EQ(c.detector.adc_bits, 14);
  EXPECT_EQ(c.detector.AdcMaxDn(), 16383);
  EXPECT_EQ(c.target.body_intensity_w_per_sr, 200.0);
  EXPECT_EQ(c.background.clutter_drift_px_per_s[1], 0.02);
  // Sampling defaults (no sampling: section in paper.yaml).
  EXPECT_EQ(c.sampling.exposure_samples, 8);
  EXPECT_TRUE(c.sampling.noise);
}

TEST(ParseRenderConfig, NegativeIntensityNamesFileLineAndKey) {
  const std::string e =
      ErrorOf(PaperTextWith("body_intensity_w_per_sr: 200.0", "body_intensity_w_per_sr: -5"));
  EXPECT_THAT(e, ::testing::MatchesRegex(
                     "paper\\.yaml:[0-9]+: render\\.target\\.body_intensity_w_per_sr: must be in "
                     "\\[0, .*\\], got -5"));
  EXPECT_THAT(ErrorOf(PaperTextWith("plume_intensity_w_per_sr: 1.0e5", "plume_intensity_w_per_sr: -1")),
              ::testing::HasSubstr("render.target.plume_intensity_w_per_sr: must be in [0, "));
}

TEST(ParseRenderConfig, PsfSigmaMustBePositive) {
  for (const char* bad : {"0", "-0.7", ".nan"}) {
    const std::string e =
        ErrorOf(PaperTextWith("psf_sigma_px: 0.7", std::string("psf_sigma_px: ") + bad));
    EXPECT_THAT(e, ::testing::HasSubstr("render.optics.psf_sigma_px: must be in [0.05, 50], got"))
        << bad;
  }
}

TEST(ParseRenderConfig, AdcBitsWithin8To16) {
  for (const char* bad : {"7", "17", "14.5"}) {
    const std::string e = ErrorOf(PaperTextWith("adc_bits: 14", std::string("adc_bits: ") + bad));
    EXPECT_THAT(e, ::testing::HasSubstr("render.detector.adc_bits: must")) << bad;
  }
  // 14 is the default.
  EXPECT_EQ(ParseText(PaperTextWith("    adc_bits: 14\n", "")).detector.adc_bits, 14);
  EXPECT_EQ(ParseText(PaperTextWith("adc_bits: 14", "adc_bits: 16")).detector.AdcMaxDn(), 65535);
}

TEST(ParseRenderConfig, CrossChecks) {
  EXPECT_THAT(ErrorOf(PaperTextWith("integration_time_s: 0.05", "integration_time_s: 0.2")),
              ::testing::HasSubstr("render.detector.integration_time_s: = 0.2 s exceeds the frame "
                                   "period 0.1 s of satellites[0].camera.frame_rate_hz"));
  EXPECT_THAT(ErrorOf(PaperTextWith("adc_bits: 14", "adc_bits: 8")),
              ::testing::HasSubstr("render.detector.bias_dn: = 500 must be below the ADC maximum 255"));
  EXPECT_THAT(ErrorOf(PaperTextWith("hot_pixels: 20", "hot_pixels: 100000")),
              ::testing::HasSubstr("render.detector.hot_pixels: must be in [0, 12288]"));
}

TEST(ParseRenderConfig, TyposAndMissingQuantitiesAreErrors) {
  EXPECT_THAT(ErrorOf(PaperTextWith("psf_sigma_px: 0.7", "psf_sigma_pix: 0.7")),
              ::testing::HasSubstr("render.optics.psf_sigma_px: is required but missing"));
  EXPECT_THAT(ErrorOf(PaperTextWith("    psf_sigma_px: 0.7\n", "    psf_sigma_px: 0.7\n    psf_sigma_pix: 0.7\n")),
              ::testing::HasSubstr("render.optics.psf_sigma_pix: unknown key"));
  EXPECT_THAT(ErrorOf(PaperTextWith("  optics:\n", "  optcs:\n")),
              ::testing::HasSubstr("render.optics: is required but missing; 'optcs' at line"));
  EXPECT_THAT(ErrorOf(PaperTextWith("render:\n", "rendr:\n")),
              ::testing::MatchesRegex("paper\\.yaml:[0-9]+: render: is required but missing; 'rendr' at line "
                                      "[0-9]+ looks like a misspelling of it"));
}

TEST(ParseRenderConfig, SamplingSettingsOverrideDefaults) {
  const RenderConfig c = ParseText(PaperTextWith(
      "  background:\n", "  sampling: {exposure_samples: 3, noise: false}\n  background:\n"));
  EXPECT_EQ(c.sampling.exposure_samples, 3);
  EXPECT_FALSE(c.sampling.noise);
  EXPECT_EQ(c.sampling.plume_step_px, 0.25);
  EXPECT_THAT(ErrorOf(PaperTextWith("  background:\n", "  sampling: {exposure_samples: 0}\n  background:\n")),
              ::testing::HasSubstr("render.sampling.exposure_samples: must be in [1, 1024]"));
}

// The optional render.atmosphere section (issue 25).
TEST(ParseRenderConfig, AtmosphereSection) {
  const RenderConfig& c = rendertest::Paper().config;
  ASSERT_TRUE(c.atmosphere.has_value());
  EXPECT_EQ(c.atmosphere->zenith_optical_depth, 50.0);
  EXPECT_EQ(c.atmosphere->absorber_scale_height_m, 4000.0);
  // Absent: no absorption, and nothing in the manifest.
  const RenderConfig without = ParseText(rendertest::PaperWithoutAtmosphere());
  EXPECT_FALSE(without.atmosphere.has_value());
  EXPECT_FALSE(RenderConfigYaml(without)["atmosphere"]);
  EXPECT_TRUE(RenderConfigYaml(c)["atmosphere"]);
  // Zero optical depth is legal (an atmosphere that absorbs nothing).
  EXPECT_EQ(ParseText(PaperTextWith("zenith_optical_depth: 50.0", "zenith_optical_depth: 0"))
                .atmosphere->zenith_optical_depth,
            0.0);
}

TEST(ParseRenderConfig, BadAtmosphereValuesNameTheKey) {
  EXPECT_THAT(ErrorOf(PaperTextWith("zenith_optical_depth: 50.0", "zenith_optical_depth: -1")),
              ::testing::MatchesRegex("paper\\.yaml:[0-9]+: render\\.atmosphere\\.zenith_optical_depth: "
                                      "must be in \\[0, .*\\], got -1"));
  EXPECT_THAT(ErrorOf(PaperTextWith("zenith_optical_depth: 50.0", "zenith_optical_depth: .nan")),
              ::testing::HasSubstr("render.atmosphere.zenith_optical_depth: must be in [0, "));
  for (const char* bad : {"0", "-4000", "1e9"}) {
    EXPECT_THAT(ErrorOf(PaperTextWith("absorber_scale_height_m: 4000.0",
                                      std::string("absorber_scale_height_m: ") + bad)),
                ::testing::HasSubstr("render.atmosphere.absorber_scale_height_m: must be in [1, 100000], got"))
        << bad;
  }
  EXPECT_THAT(ErrorOf(PaperTextWith("absorber_scale_height_m: 4000.0", "absorber_scale_height_km: 4")),
              ::testing::HasSubstr("render.atmosphere.absorber_scale_height_m: is required but missing"));
  EXPECT_THAT(ErrorOf(PaperTextWith("    absorber_scale_height_m: 4000.0",
                                    "    absorber_scale_height_m: 4000.0\n    zenith_optical_dept: 5")),
              ::testing::HasSubstr("render.atmosphere.zenith_optical_dept: unknown key"));
  EXPECT_THAT(ErrorOf(PaperTextWith("  atmosphere:\n", "  atmosphere: 3\n  old_atmosphere:\n")),
              ::testing::HasSubstr("render.atmosphere"));
}

TEST(RenderConfigYaml, RoundTripsThroughTheParser) {
  const RenderConfig& c = rendertest::Paper().config;
  YAML::Node root = YAML::Load(rendertest::Paper().text);
  root["render"] = RenderConfigYaml(c);
  const RenderConfig back = ParseText(YAML::Dump(root));
  EXPECT_EQ(back.optics.psf_sigma_px, c.optics.psf_sigma_px);
  EXPECT_EQ(back.detector.full_well_e, c.detector.full_well_e);
  EXPECT_EQ(back.background.clutter_drift_px_per_s, c.background.clutter_drift_px_per_s);
  EXPECT_EQ(back.sampling.gaussian_shot_noise_min_e, c.sampling.gaussian_shot_noise_min_e);
  ASSERT_TRUE(back.atmosphere.has_value());
  EXPECT_EQ(back.atmosphere->zenith_optical_depth, c.atmosphere->zenith_optical_depth);
  EXPECT_EQ(back.atmosphere->absorber_scale_height_m, c.atmosphere->absorber_scale_height_m);
}

}  // namespace
}  // namespace irtrack::render
