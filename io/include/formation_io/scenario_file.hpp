// Scenario files (YAML): parsing and validation. Every problem is reported
// before anything runs, as "FILE:LINE:COLUMN: KEY: problem".
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "formation/scenario.hpp"
#include "formation_io/printable.hpp"

namespace formation::io {

/// A scenario file that cannot be used; what() names the file, line and key.
/// The message is made printable (Printable): bytes it quotes from the input
/// reach the terminal escaped.
class ScenarioError : public std::runtime_error {
 public:
  explicit ScenarioError(const std::string& message);
  /// Several errors, one per line (each made printable on its own).
  explicit ScenarioError(const std::vector<std::string>& messages);
};

/// Robots must start at least this far apart [m]: the repulsion of Eq. 3 is
/// singular where two agents coincide (and taken as zero there, so they
/// would never separate).
inline constexpr double kMinStartSeparation_m = 0.02;

/// At most this many errors of one file are reported (one per line of
/// ScenarioError::what(), in file order); a note says how many more there were.
inline constexpr size_t kMaxScenarioErrors = 20;

/// Reads and validates a scenario file. Throws ScenarioError with every
/// error found (up to kMaxScenarioErrors): unknown keys (with the closest
/// valid key: "unknown key center_m (did you mean centre_m?)"), missing keys,
/// values of the wrong type or out of range. Checks that combine sections
/// (robots against obstacles, the held exchange, the laws' roster checks)
/// run once the values they read are valid.
///
/// A top-level `extends: PATH` (relative to the file that names it) starts
/// from another scenario: its keys are merged under this file's, mappings
/// key by key, lists and scalars replaced; `name` and `description` are
/// never inherited. Chains are followed, a cycle is an error. Every error
/// names the file its key came from.
Scenario LoadScenario(const std::string& path);

/// Parses and validates scenario text; `source` names it in messages (and
/// is the file an `extends:` path is relative to).
Scenario ParseScenario(const std::string& yaml_text, const std::string& source);

/// The scenario file after `extends:` is resolved: the merged YAML
/// (formation_sim --print-scenario). Throws ScenarioError for a file that
/// cannot be read or merged (the merged result is not validated).
std::string MergedScenarioText(const std::string& path);

/// Whether the scenario file at `path` starts from another (a top-level
/// `extends:`); false for a file that cannot be read or parsed.
bool ScenarioExtends(const std::string& path);

/// Rejects what a YAML loader would otherwise accept silently: the same key
/// twice in one mapping, at any depth ("FILE:LINE:COL: KEY: duplicate key,
/// first at line L"), and a second document in the stream. Syntax errors are
/// reported as FILE:LINE:COL: problem. Throws ScenarioError. Every YAML file
/// the project reads goes through this before yaml-cpp loads it.
void CheckYamlStructure(const std::string& yaml_text, const std::string& source);

/// Name of a scenario kind as written in files ("navigation", ...).
const char* KindName(ScenarioKind kind);

/// Name of an exchange mode as written in files and on command lines
/// ("direct", "relay").
const char* ExchangeName(ExchangeMode mode);
/// The exchange mode of a name; throws ScenarioError for any other text.
ExchangeMode ExchangeFromName(const std::string& name);

/// A node's command line over the scenario: `exchange` ("direct", "relay";
/// "": keep network.exchange) replaces the scenario's exchange mode, and
/// relay is refused with the real-time clock (`realtime`): it relays step
/// k-1 in tick k, a lockstep exchange. A scenario with network.radio needs
/// relay (the robots apply the radio to the relayed states). Throws
/// ScenarioError.
void ApplyExchange(Scenario& scenario, const std::string& exchange, bool realtime);

}  // namespace formation::io
