// formation_sim_bench: throughput of the simulator core (StepTeam, no I/O)
// for a navigation team of N robots, and the error of the far-field option.
//
//   formation_sim_bench --robots 4,16,64,250,1000 --seconds 1
//   formation_sim_bench --robots 1000 --far-field 1.0 --compare
//
// Scenario: CircleScenario below (every robot active and moving for the
// whole run). One line of JSON per N.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "formation/navigation.hpp"
#include "formation/team.hpp"
#include "formation_io/command_line.hpp"
#include "formation_io/scenario_file.hpp"

namespace {

using namespace formation;
using Clock = std::chrono::steady_clock;

/// The benchmark team: N robots at rest on a circle 2 mm (--offset) inside the predicted
/// radius r*, fixed centre, k_r = 111.1 N m^2/C^2 (the paper's alpha = 1
/// value), alpha = max(1, N / 2 pi) m (neighbours about 1 m apart) and k_sk
/// such that the radial stiffness 2 k_sk alpha^2 is three times the
/// destabilising transverse stiffness 2.08 k_r / d^3 of neighbours d apart.
/// Why not the paper's gains for every N: the peers' positions are held over
/// the 10 ms sample, so the coupling between agents is integrated with a
/// 10 ms zero-order hold; neighbours a few cm apart (what alpha ~ 1 gives
/// for hundreds of agents) make that coupling stiff enough to diverge, and a
/// ring confined less than its neighbours repel buckles (zig-zag). This
/// family is stable for N = 2 .. 1000 and keeps every robot moving.
double g_offset_m = 0.002;  ///< start this far inside r* (--offset)

std::string CircleScenario(int n, double seconds, double far_field_m) {
  FormationParams f;
  f.alpha_m = std::max(1.0, n / (2.0 * std::numbers::pi));
  f.k_r = 111.1;
  const double d = 2.0 * std::numbers::pi * f.alpha_m / n;
  f.k_sk = 3.0 * 2.08 * f.k_r / (d * d * d) / (2.0 * f.alpha_m * f.alpha_m);
  const double r = EquilibriumRadius(f, 1.0, n) - g_offset_m;
  std::ostringstream y;
  y.precision(17);
  y << "name: circle_n" << n << "\nkind: navigation\nduration_s: " << seconds
    << "\nsample_time_s: 0.01\nsubsteps: 5\nformation: {alpha_m: " << f.alpha_m
    << ", k_sk: " << f.k_sk << ", k_r: " << f.k_r;
  if (far_field_m > 0) y << ", far_field_m: " << far_field_m;  // (older builds lack the key)
  y << "}\n"
    << "centre: {position_m: [0.0, 0.0], law: {kind: none}}\noutput: {plots: false}\nrobots:\n";
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * std::numbers::pi * i / n;
    y << "  - {id: " << i + 1 << ", position_m: [" << r * std::cos(a) << ", " << r * std::sin(a)
      << "]}\n";
  }
  return y.str();
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> robots{4, 16, 64, 250, 1000};
  double seconds = 1.0, far_field = 0.0;
  bool compare = false;
  std::string write_scenario;
  std::string isa_name = "best";
  CLI::App app{"formation_sim_bench: StepTeam throughput for N robots on a circle (no I/O)"};
  app.add_option("--robots", robots, "team sizes")->delimiter(',');
  app.add_option("--seconds", seconds, "simulated time per team size [s]");
  app.add_option("--far-field", far_field, "far-field radius [m] (0: exact, the default)");
  app.add_option("--offset", g_offset_m,
                 "start this far inside the predicted radius [m] (default 0.002)");
  app.add_flag("--compare", compare,
               "also run the exact sums side by side and report the far-field error");
  app.add_option("--isa", isa_name,
                 "instruction set of the lane sums: best, avx512, avx2, sse2, scalar");
  app.add_option("--write-scenario", write_scenario,
                 "write the scenario of the (single) team size to this file and exit");
  if (const auto exit_code = formation::io::ParseCommandLine(app, argc, argv)) return *exit_code;
  const std::optional<InstructionSet> isa = ParseInstructionSet(isa_name);
  if (!isa) {
    std::fprintf(stderr, "instruction set %s not available\n", isa_name.c_str());
    return 2;
  }
  if (!write_scenario.empty()) {
    std::FILE* f = std::fopen(write_scenario.c_str(), "w");
    if (!f) return 1;
    const std::string text = CircleScenario(robots.at(0), seconds, far_field);
    std::fwrite(text.data(), 1, text.size(), f);
    std::fclose(f);
    return 0;
  }
  for (int n : robots) {
    Scenario s = io::ParseScenario(CircleScenario(n, seconds, far_field), "bench");
    s.navigation.repulsion.instruction_set = *isa;
    TeamState state = MakeTeamState(s);
    std::vector<TeamEvent> events;
    Scenario exact_s = s;
    exact_s.navigation.repulsion.far_field_m = 0.0;
    TeamState exact = MakeTeamState(exact_s);
    double max_dev = 0.0, wall = 0.0, max_speed = 0.0;
    const long long steps = s.StepCount();
    for (long long k = 0; k < steps; ++k) {
      const Clock::time_point t0 = Clock::now();
      StepTeam(s, state, events);
      wall += std::chrono::duration<double>(Clock::now() - t0).count();
      if (compare) {
        StepTeam(exact_s, exact, events);
        for (size_t i = 0; i < state.members.size(); ++i) {
          max_dev =
              std::max(max_dev, (state.members[i].agent.p_m - exact.members[i].agent.p_m).norm());
          max_speed = std::max(max_speed, exact.members[i].agent.v_mps.norm());
        }
      }
    }
    const double robot_steps = static_cast<double>(n) * static_cast<double>(steps);
    std::printf(
        "{\"robots\": %d, \"steps\": %lld, \"wall_s\": %.6f, \"robot_steps_per_s\": %.1f, "
        "\"real_time_factor\": %.4f, \"far_field_m\": %g, \"isa\": \"%s\"",
        n, steps, wall, robot_steps / wall, s.duration_s / wall, far_field,
        InstructionSetName(*isa));
    if (compare) {
      // Radius about the centre at the end, exact vs approximate.
      double r_exact = 0.0, r_approx = 0.0;
      for (size_t i = 0; i < state.members.size(); ++i) {
        r_exact += exact.members[i].agent.p_m.norm() / n;
        r_approx += state.members[i].agent.p_m.norm() / n;
      }
      std::printf(
          ", \"max_position_error_m\": %.3e, \"mean_radius_exact_m\": %.9f, "
          "\"mean_radius_approx_m\": %.9f, \"max_speed_mps\": %.4g, \"offset_m\": %g",
          max_dev, r_exact, r_approx, max_speed, g_offset_m);
    }
    std::printf("}\n");
    std::fflush(stdout);
  }
  return 0;
}
