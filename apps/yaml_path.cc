// SPDX-License-Identifier: MIT
#include "apps/yaml_path.h"

#include <cctype>

#include "core/error.h"

namespace irtrack::apps {

namespace {

bool IsKeyChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
}

std::string KindOf(const YAML::Node& node) {
  if (node.IsMap()) return "a map";
  if (node.IsSequence()) return "a list";
  if (node.IsNull()) return "null";
  return "a scalar";
}

// Walks `steps[s]` from `node` (whose path text is `at`), index `i` of the
// step's indices (i == -1: the key itself is next).
class Setter {
 public:
  Setter(const YamlPath& path, const std::string& value, const std::string& file)
      : path_(path), value_(value), file_(file) {}

  int Walk(YAML::Node node, size_t s, int i, const std::string& at) const {
    const std::vector<YamlPathStep>& steps = path_.steps();
    if (s == steps.size()) return SetLeaf(node, at);
    const YamlPathStep& step = steps[s];
    if (i < 0) {
      if (!node.IsMap()) Fail(at + " is " + KindOf(node) + ", not a map with key '" + step.key + "'");
      const std::string here = at.empty() ? step.key : at + "." + step.key;
      for (auto it = node.begin(); it != node.end(); ++it) {
        if (it->first.IsScalar() && it->first.Scalar() == step.key) {
          return Continue(it->second, s, 0, here);
        }
      }
      Fail(here + " does not exist in the scenario (--vary changes keys the file has; it never adds one)");
    }
    const long long index = step.indices[static_cast<size_t>(i)];
    if (!node.IsSequence()) Fail(at + " is " + KindOf(node) + ", not a list");
    const long long size = static_cast<long long>(node.size());
    if (index == YamlPathStep::kEvery) {
      if (size == 0) Fail(at + " is an empty list: [*] selects nothing");
      int count = 0;
      for (long long k = 0; k < size; ++k) {
        count += Continue(node[static_cast<size_t>(k)], s, i + 1, at + "[" + std::to_string(k) + "]");
      }
      return count;
    }
    if (index >= size) {
      Fail(at + "[" + std::to_string(index) + "] does not exist (" + at + " has " + std::to_string(size) +
           (size == 1 ? " element)" : " elements)"));
    }
    return Continue(node[static_cast<size_t>(index)], s, i + 1, at + "[" + std::to_string(index) + "]");
  }

 private:
  // After index i of step s: the next index of the same step, or the next step.
  int Continue(YAML::Node node, size_t s, int i, const std::string& at) const {
    if (static_cast<size_t>(i) < path_.steps()[s].indices.size()) return Walk(node, s, i, at);
    return Walk(node, s + 1, -1, at);
  }

  int SetLeaf(YAML::Node node, const std::string& at) const {
    if (!node.IsScalar()) {
      Fail(at + " is " + KindOf(node) + "; --vary replaces scalar values only");
    }
    node = value_;  // Assign keeps the node (and its mark); operator=(Node) would not.
    return 1;
  }

  [[noreturn]] void Fail(const std::string& what) const {
    throw ConfigError(file_ + ": --vary " + path_.text() + ": " + what);
  }

  const YamlPath& path_;
  const std::string& value_;
  const std::string& file_;
};

}  // namespace

YamlPath YamlPath::Parse(const std::string& text) {
  YamlPath path;
  path.text_ = text;
  auto fail = [&](const std::string& what) {
    throw ConfigError("--vary key '" + text + "': " + what +
                      " (expected a path such as satellites[0].camera.frame_rate_hz or satellites[*].longitude_deg)");
  };
  size_t p = 0;
  while (true) {
    YamlPathStep step;
    while (p < text.size() && IsKeyChar(text[p])) step.key += text[p++];
    if (step.key.empty()) fail("empty key at character " + std::to_string(p + 1));
    while (p < text.size() && text[p] == '[') {
      const size_t close = text.find(']', p);
      if (close == std::string::npos) fail("unclosed '['");
      const std::string inside = text.substr(p + 1, close - p - 1);
      if (inside == "*") {
        step.indices.push_back(YamlPathStep::kEvery);
      } else {
        if (inside.empty() || inside.size() > 9) fail("bad index '[" + inside + "]'");
        for (const char c : inside) {
          if (!std::isdigit(static_cast<unsigned char>(c))) fail("bad index '[" + inside + "]'");
        }
        step.indices.push_back(std::stoll(inside));
      }
      p = close + 1;
    }
    path.steps_.push_back(std::move(step));
    if (p == text.size()) break;
    if (text[p] != '.') fail(std::string("unexpected '") + text[p] + "' at character " + std::to_string(p + 1));
    ++p;
  }
  return path;
}

int SetYamlScalar(YAML::Node root, const YamlPath& path, const std::string& value, const std::string& file) {
  return Setter(path, value, file).Walk(root, 0, -1, "");
}

}  // namespace irtrack::apps
