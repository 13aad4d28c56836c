// The command-line boundary every program shares: CLI11 parses, and a usage
// error ends the program with exit code 2 (CLI11's own codes, 105 for a bad
// value or 108 for excluded options, would each mean something else to a
// calling script), after CLI11 has printed what was wrong.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>

namespace formation::io {

/// Exit code of a command line that cannot be run (unknown option, bad
/// value, missing argument, excluded combination).
inline constexpr int kUsageExitCode = 2;

/// Parses the command line into `app`'s options. Returns nothing when the
/// program should go on, or the code it should exit with at once: 0 after
/// --help (printed), kUsageExitCode after a usage error (explained on
/// stderr).
inline std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return std::nullopt;
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kUsageExitCode;
  }
}

}  // namespace formation::io
