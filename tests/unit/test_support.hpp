// Helpers shared by the unit tests.
#pragma once

#include <string>

#include "formation/team.hpp"
#include "formation_io/scenario_file.hpp"

namespace formation::test {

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
