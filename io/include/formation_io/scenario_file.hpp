// Scenario files (YAML): parsing and validation. Every problem is reported
// before anything runs, as "FILE:LINE:COLUMN: KEY: problem".
#pragma once

#include <stdexcept>
#include <string>

#include "formation/scenario.hpp"

namespace formation::io {

/// A scenario file that cannot be used; what() names the file, line and key.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads and validates a scenario file. Throws ScenarioError.
Scenario LoadScenario(const std::string& path);

/// Parses and validates scenario text; `source` names it in messages.
Scenario ParseScenario(const std::string& yaml_text, const std::string& source);

/// Name of a scenario kind as written in files ("navigation", ...).
const char* KindName(ScenarioKind kind);

}  // namespace formation::io
