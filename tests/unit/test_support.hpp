// Helpers shared by the unit tests.
#pragma once

#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "formation/team.hpp"
#include "formation_io/scenario_file.hpp"

namespace formation::test {

inline constexpr double kPi = std::numbers::pi;

/// The whole content of a file ("" if it cannot be read).
inline std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// Path of a file in the source tree.
inline std::string SourcePath(const std::string& relative) {
  return std::string(FORMATION_SOURCE_DIR) + "/" + relative;
}

/// Runs a navigation scenario for `steps` samples (all of it if negative).
inline TeamState RunTeam(const Scenario& scenario, long long steps = -1) {
  TeamState state = MakeTeamState(scenario);
  std::vector<TeamEvent> events;
  const long long n = steps < 0 ? scenario.StepCount() : steps;
  while (state.step < n) StepTeam(scenario, state, events);
  return state;
}

}  // namespace formation::test
