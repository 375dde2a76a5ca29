// SPDX-License-Identifier: MIT
// Shared fixtures of the render tests: the reference scenario
// (data/scenarios/paper.yaml) simulated once, and helpers that make small
// cameras and quiet configurations so each test runs in milliseconds.
#pragma once

#include <string>
#include <vector>

#include "render/frame_renderer.h"
#include "render/render_config.h"
#include "sim/scenario.h"

namespace irtrack::render::rendertest {

struct Reference {
  sim::Scenario scenario;
  RenderConfig config;
  sim::TruthTrajectory truth;
  std::vector<sim::SatelliteCamera> cameras;
  std::string text;  // the YAML file's text
};

// paper.yaml, parsed and flown once per test binary.
const Reference& Paper();

// A frame of camera `camera` in the middle of the midcourse phase, of boost,
// and in the terminal phase.
long long MidcourseFrame(const Reference& ref, size_t camera = 0);
long long BoostFrame(const Reference& ref, size_t camera = 0);
long long TerminalFrame(const Reference& ref, size_t camera = 0);

// A width x height window of `camera` around the truth of frame `frame`,
// shifted so that the apparent body position has the subpixel phase
// (du, dv) in [0, 1)^2 relative to a pixel centre (the principal point is
// moved; nothing else changes).
sim::SatelliteCamera WindowAround(const Reference& ref, size_t camera, long long frame,
                                  int width_px, int height_px, double du, double dv);

// `config` without clutter, fixed patterns and defects.
RenderConfig WithoutPatterns(RenderConfig config);

// Replaces the first occurrence of `from` in the reference YAML text by `to`
// (it must occur).
std::string PaperTextWith(const std::string& from, const std::string& to);

// The reference YAML text without its render.atmosphere section (the keys
// under `  atmosphere:`; it must occur): the scenario as it was before
// issue 25, with no atmospheric absorption.
std::string PaperWithoutAtmosphere();

// `ref.config` without the atmosphere section.
RenderConfig WithoutAtmosphere(RenderConfig config);

}  // namespace irtrack::render::rendertest
