// No allocation per step once running: counts every operator new while the
// core steps a team (StepTeam on the portable and the best instruction set,
// StepRobotTeam, StepNavigation) and while the recorder records samples,
// after a warm-up of a few steps (none for StepNavigation). Its own binary,
// since it replaces the global operator new.
#include <gtest/gtest.h>

#include <unistd.h>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <new>
#include <sstream>
#include <string>
#include <vector>

#include "formation/team.hpp"
#include "formation_io/run_recorder.hpp"
#include "formation_io/scenario_file.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  return operator new(n);
}
void* operator new(std::size_t n, std::align_val_t a) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p =
          std::aligned_alloc(static_cast<std::size_t>(a), (n + static_cast<std::size_t>(a) - 1) &
                                                              ~(static_cast<std::size_t>(a) - 1)))
    return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) {
  return operator new(n, a);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

namespace formation {
namespace {

std::string SourcePath(const std::string& relative) {
  return std::string(FORMATION_SOURCE_DIR) + "/" + relative;
}

/// A 12-robot navigation team that crosses an obstacle (zone events happen
/// during the counted steps) and loses a robot.
Scenario NavigationScenario(double far_field_m) {
  std::ostringstream y;
  y << "name: alloc\nkind: navigation\nduration_s: 20.0\n"
    << "formation: {alpha_m: 1.0, far_field_m: " << far_field_m << "}\n"
    << "centre: {position_m: [0.0, 0.0], law: {kind: constant, force_N: [2.0, 2.0]}}\n"
    << "obstacles:\n  - {id: 1, centre_m: [4.0, 4.0], half_extent_m: [0.5, 0.5], influence_m: "
       "1.5}\n"
    << "faults:\n  - {robot_id: 3, time_s: 5.0}\nrobots:\n";
  for (int i = 0; i < 12; ++i) {
    y << "  - {id: " << i + 1 << ", position_m: [" << 2.0 * std::cos(0.5 * i) << ", "
      << 2.0 * std::sin(0.5 * i) << "]}\n";
  }
  return io::ParseScenario(y.str(), "alloc.yaml");
}

TEST(NoAllocationPerStep, StepTeam) {
  for (double far : {0.0, 1.0}) {
    for (InstructionSet isa : {InstructionSet::kScalar, BestInstructionSet()}) {
      Scenario s = NavigationScenario(far);
      s.navigation.repulsion.instruction_set = isa;
      TeamState state = MakeTeamState(s);
      std::vector<TeamEvent> events;
      for (int k = 0; k < 5; ++k) StepTeam(s, state, events);  // warm-up: buffers grow once
      const long before = g_allocations.load();
      long zone_events = 0;
      while (state.step < s.StepCount()) {
        StepTeam(s, state, events);
        zone_events += static_cast<long>(events.size());
      }
      EXPECT_EQ(g_allocations.load() - before, 0)
          << "far_field " << far << ", " << InstructionSetName(isa);
      EXPECT_GT(zone_events, 0);  // the run did produce events without allocating
    }
  }
}

TEST(NoAllocationPerStep, StepNavigation) {
  for (double far : {0.0, 1.0}) {
    const Scenario s = NavigationScenario(far);
    TeamState state = MakeTeamState(s);
    TeamMember& m = state.members[0];
    // No warm-up: the plain step has no buffers, not even on its first call.
    const long before = g_allocations.load();
    for (int k = 0; k < 500; ++k)
      StepNavigation(s.navigation, m.robot_id, state.exchange, m.agent, m.centre);
    EXPECT_EQ(g_allocations.load() - before, 0) << "far_field " << far;
  }
}

TEST(NoAllocationPerStep, StepRobotTeamIntegrated) {
  const Scenario s = io::LoadScenario(SourcePath("scenarios/integrated_alpha3_obstacle.yaml"));
  const OnboardModel onboard = s.Onboard();
  RobotTeamState state = MakeRobotTeamState(s);
  std::vector<TeamEvent> events;
  std::vector<MemberSample> samples;
  for (int k = 0; k < 5; ++k) StepRobotTeam(s, onboard, state, events, samples);
  const long before = g_allocations.load();
  long n_events = 0;
  while (state.step < 6000) {  // hold, batches and the obstacle zone
    StepRobotTeam(s, onboard, state, events, samples);
    n_events += static_cast<long>(events.size());
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(n_events, 0);
}

TEST(NoAllocationPerStep, RecorderAddSample) {
  const std::string path = SourcePath("scenarios/integrated_alpha3_obstacle.yaml");
  const Scenario s = io::LoadScenario(path);
  const OnboardModel onboard = s.Onboard();
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("formation_alloc_test_" + std::to_string(getpid()));
  {
    io::RunRecorder recorder(s, path, out);
    RobotTeamState state = MakeRobotTeamState(s);
    std::vector<TeamEvent> events;
    std::vector<MemberSample> samples;
    std::vector<io::TrajectoryRow> rows;
    std::vector<PeerState> team;
    rows.reserve(s.robots.size());
    team.reserve(s.robots.size());
    long before = 0;
    for (int k = 0; k < 3000; ++k) {
      if (k == 5) before = g_allocations.load();
      const long long step = state.step;
      StepRobotTeam(s, onboard, state, events, samples);
      rows.clear();
      team.clear();
      for (const MemberSample& m : samples) {
        rows.push_back(io::RobotRow(static_cast<double>(step) * s.navigation.sample_time_s, m));
        team.push_back(m.nav);
      }
      recorder.AddSample(step, rows, team);  // trajectory rows and the run metrics
    }
    EXPECT_EQ(g_allocations.load() - before, 0);
    recorder.Fail("test");
  }
  std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace formation
