// SPDX-License-Identifier: MIT
// libFuzzer target: scenario text -> ConfigReader -> ParseScenario and
// ParseRenderConfig. Any irtrack::Error is a refusal (fine); anything else
// escaping (a YAML exception, a crash, a sanitizer report) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/config_reader.h"
#include "fuzz/fuzz_util.h"
#include "render/render_config.h"
#include "sim/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  irtrack::fuzz::Refused([&] {
    const irtrack::ConfigReader root = irtrack::ConfigReader::FromString(text, "fuzz.yaml");
    const irtrack::sim::Scenario scenario = irtrack::sim::ParseScenario(root);
    if (root.Has("render")) irtrack::render::ParseRenderConfig(root, scenario);
  });
  return 0;
}
