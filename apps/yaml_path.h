// SPDX-License-Identifier: MIT
// Key paths into a YAML document, as `irtrack campaign --vary` names them:
//
//   render.optics.psf_sigma_px                  map keys separated by '.'
//   satellites[0].longitude_deg          [N]: the N-th element (0-based) of a list
//   satellites[*].camera.frame_rate_hz   [*]: every element of a list
//
// A key is [A-Za-z0-9_-]+; each step may carry any number of [N] / [*]
// (lists of lists). The same text is the path ConfigReader prints in its
// errors, so a --vary KEY reads like the error a bad value of it gives.
//
// Setting a path only replaces scalars that exist: a key or an index that
// the document lacks is a ConfigError naming the path (a typo must fail, it
// must never create a key that the scenario parser would then reject or,
// worse, that a default would hide). The replaced scalar keeps its position
// in the file (YAML mark), so a bad value's error still names the line.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

namespace irtrack::apps {

struct YamlPathStep {
  static constexpr long long kEvery = -1;  // [*]
  std::string key;
  std::vector<long long> indices;  // each >= 0, or kEvery
};

class YamlPath {
 public:
  // Throws ConfigError naming `text` on a syntax error (empty key, bad
  // index, stray character).
  static YamlPath Parse(const std::string& text);

  const std::string& text() const { return text_; }
  const std::vector<YamlPathStep>& steps() const { return steps_; }

 private:
  std::string text_;
  std::vector<YamlPathStep> steps_;
};

// Replaces every scalar `path` names in `root` (changed in place) by
// `value` (a YAML scalar: it is parsed by whoever reads the key) and returns
// how many it replaced (>= 1). Throws ConfigError "`file`: KEY: what" when a
// key or index is absent, an index is out of range, a step meets a scalar
// or `[*]` a non-list, or the path ends at a map or a list.
int SetYamlScalar(YAML::Node root, const YamlPath& path, const std::string& value,
                  const std::string& file);

}  // namespace irtrack::apps
