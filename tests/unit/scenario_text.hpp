// A small valid scenario and helpers shared by the scenario-file tests:
// edit one piece of the text, parse it, read the error.
#pragma once

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "formation_io/scenario_file.hpp"

namespace formation::io::scenario_text {

inline constexpr const char* kValid = R"(name: t
duration_s: 2.0
formation: {alpha_m: 1.0}
centre:
  position_m: [0, 0]
obstacles:
  - {id: 1, shape: circle, centre_m: [5, 5], radius_m: 1.0, influence_m: 1.0}
robots:
  - {id: 1, position_m: [0, 2]}
  - {id: 2, position_m: [1, 2]}
)";

/// The loader's message for `text`, or "" if it is accepted.
inline std::string ErrorOf(const std::string& text) {
  try {
    ParseScenario(text, "bad.yaml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

/// Replaces the first occurrence of `from` in the valid scenario.
inline std::string Edit(const std::string& from, const std::string& to) {
  std::string s = kValid;
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

/// The lines of a text (an error message holds one error per line).
inline std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

}  // namespace formation::io::scenario_text
