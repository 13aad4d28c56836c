// The launcher's supervision without DDS: small shell commands stand in for
// the nodes (a lead that ends, members that end, ignore SIGTERM, freeze or
// crash), and every bound of docs/launcher.md is checked: the grace period,
// SIGTERM then SIGKILL, the time-out, a frozen (SIGSTOP) process, Ctrl-C.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "formation_launch/supervisor.hpp"

namespace formation::launch {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

class SupervisorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char dir[] = "/tmp/formation_launch_test.XXXXXX";
    ASSERT_NE(::mkdtemp(dir), nullptr);
    logs_ = dir;
    policy_.core_pattern = "core";
    policy_.cwd = logs_;
    // The crash tests dump no core (ulimit -c 0): a crash is still named
    // by its signal.
    rlimit none{0, 0};
    getrlimit(RLIMIT_CORE, &saved_core_limit_);
    none.rlim_max = saved_core_limit_.rlim_max;
    setrlimit(RLIMIT_CORE, &none);
    params_.timeout_s = 30;
    params_.grace_s = 0.3;
    params_.term_wait_s = 0.5;
    params_.poll_s = 0.02;
  }
  void TearDown() override {
    setrlimit(RLIMIT_CORE, &saved_core_limit_);
    fs::remove_all(logs_);
  }
  /// Starts `script` under sh -c as process `name`.
  Process& Start(Team& team, const std::string& name, const std::string& script, Role role) {
    return team.Start({name, {"sh", "-c", script}, {}, logs_ + "/" + name + ".log", ""}, role);
  }
  /// A command that ignores SIGTERM (and `more` signals), says so in
  /// `ready` and then sleeps: WaitReady before any signal can reach it.
  std::string IgnoringTerm(const std::string& ready, const std::string& more = "") {
    return "trap '' TERM " + more + "; touch " + logs_ + "/" + ready + "; exec sleep 100";
  }
  void WaitReady(const std::string& ready) {
    for (int i = 0; i < 1000 && !fs::exists(logs_ + "/" + ready); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_TRUE(fs::exists(logs_ + "/" + ready)) << "the child did not start within 10 s";
  }
  SupervisionResult Run(Team& team) { return Supervise(team, params_, policy_, logs_, err_); }
  std::string Summary(const SupervisionResult& r) {
    std::string s;
    for (const std::string& item : r.summary) s += item + "|";
    return s;
  }

  std::string logs_;
  CorePolicy policy_;
  SupervisionParams params_;
  std::ostringstream err_;
  rlimit saved_core_limit_{};
};

TEST_F(SupervisorTest, TheLeadsExitCodeIsTheRunsAndMembersThatEndAreNotStopped) {
  Team team;
  Start(team, "world", "sleep 0.2; exit 3", Role::kLead);
  Start(team, "planner", "sleep 0.1", Role::kMember);
  const SupervisionResult r = Run(team);
  EXPECT_EQ(r.cause, EndCause::kEnded);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(Summary(r), "world: exit 3|planner: exit 0|");
  EXPECT_EQ(err_.str(), "");
}

TEST_F(SupervisorTest, AMemberStillRunningAfterTheGraceGetsSigterm) {
  Team team;
  Start(team, "world", "sleep 0.2", Role::kLead);
  Start(team, "robot_1", "exec sleep 100", Role::kMember);
  const auto t0 = Clock::now();
  const SupervisionResult r = Run(team);
  const double took = Since(t0);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(Summary(r), "world: exit 0|robot_1: stopped (143)|");
  EXPECT_NE(err_.str().find("robot_1 (pid " + std::to_string(team.processes()[1].pid()) +
                            ") still running 0.3 s after the world ended: SIGTERM; exit 143"),
            std::string::npos)
      << err_.str();
  EXPECT_EQ(err_.str().find("SIGKILL"), std::string::npos) << err_.str();
  // The world's 0.2 s, then the grace of 0.3 s; no SIGKILL wait.
  EXPECT_GE(took, 0.5);
  EXPECT_LT(took, 0.5 + params_.term_wait_s + 2.0);
}

TEST_F(SupervisorTest, AMemberThatIgnoresSigtermGetsSigkillAfterTheTermWait) {
  Team team;
  Start(team, "world", "sleep 0.3", Role::kLead);
  Start(team, "robot_1", IgnoringTerm("ready"), Role::kMember);
  WaitReady("ready");
  const auto t0 = Clock::now();
  const SupervisionResult r = Run(team);
  const double took = Since(t0);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(Summary(r), "world: exit 0|robot_1: stopped (137)|");
  EXPECT_NE(err_.str().find("still running 0.3 s after the world ended: SIGTERM, SIGKILL 0.5 s "
                            "later; exit 137"),
            std::string::npos)
      << err_.str();
  EXPECT_GE(took, params_.grace_s + params_.term_wait_s);
  EXPECT_LT(took, 0.3 + params_.grace_s + params_.term_wait_s + 2.0);
}

TEST_F(SupervisorTest, ALeadThatDoesNotEndInTimeIsStoppedWithExit124) {
  params_.timeout_s = 0.5;
  Team team;
  Start(team, "world", "exec sleep 100", Role::kLead);
  Start(team, "planner", "exec sleep 100", Role::kMember);
  const auto t0 = Clock::now();
  const SupervisionResult r = Run(team);
  const double took = Since(t0);
  EXPECT_EQ(r.cause, EndCause::kTimeout);
  EXPECT_EQ(r.exit_code, kTimeoutExitCode);
  EXPECT_EQ(Summary(r), "world: stopped (143)|planner: stopped (143)|");
  EXPECT_NE(err_.str().find("the world has not finished within --timeout 0.5 s: stopping the run"),
            std::string::npos)
      << err_.str();
  EXPECT_NE(err_.str().find("still running when the run was stopped: SIGTERM; exit 143"),
            std::string::npos)
      << err_.str();
  // No grace after a time-out.
  EXPECT_GE(took, 0.5);
  EXPECT_LT(took, 0.5 + 2.0);
}

TEST_F(SupervisorTest, WithoutALeadTheMembersDecideAndTheTimeoutHolds) {
  params_.timeout_s = 0.4;
  Team team;
  Start(team, "robot_1", "exit 0", Role::kMember);
  Start(team, "robot_2", "exec sleep 100", Role::kMember);
  const SupervisionResult r = Run(team);
  EXPECT_EQ(r.cause, EndCause::kTimeout);
  EXPECT_EQ(r.exit_code, kTimeoutExitCode);
  EXPECT_EQ(Summary(r), "world: not started here|robot_1: exit 0|robot_2: stopped (143)|");
  EXPECT_NE(err_.str().find("the processes have not finished within --timeout 0.4 s"),
            std::string::npos);
}

TEST_F(SupervisorTest, WithoutALeadAFailingMembersExitCodeIsTheRuns) {
  Team team;
  Start(team, "robot_1", "exit 0", Role::kMember);
  Start(team, "robot_2", "sleep 0.1; exit 5", Role::kMember);
  const SupervisionResult r = Run(team);
  EXPECT_EQ(r.cause, EndCause::kEnded);
  EXPECT_EQ(r.exit_code, 5);
}

TEST_F(SupervisorTest, AFrozenMemberIsNamedAndStillEndsBySigtermWithSigcont) {
  Team team;
  Start(team, "world", "sleep 0.4", Role::kLead);
  Process& robot = Start(team, "robot_1", "exec sleep 100", Role::kMember);
  ASSERT_EQ(::kill(robot.pid(), SIGSTOP), 0);
  const SupervisionResult r = Run(team);
  EXPECT_EQ(r.exit_code, 0);
  // SIGCONT with the SIGTERM: the stopped process acts on it, no SIGKILL.
  EXPECT_EQ(Summary(r), "world: exit 0|robot_1: stopped (143)|");
  EXPECT_NE(err_.str().find("robot_1 (pid " + std::to_string(robot.pid()) +
                            ") stopped (SIGSTOP), still running 0.3 s after the world ended: "
                            "SIGTERM; exit 143"),
            std::string::npos)
      << err_.str();
}

TEST_F(SupervisorTest, AFrozenLeadAloneEndsTheRunAfterTheGrace) {
  Team team;
  Process& world = Start(team, "world", "exec sleep 100", Role::kLead);
  Start(team, "planner", "exit 0", Role::kMember);
  ASSERT_EQ(::kill(world.pid(), SIGSTOP), 0);
  const auto t0 = Clock::now();
  const SupervisionResult r = Run(team);
  EXPECT_EQ(r.cause, EndCause::kLeadStopped);
  EXPECT_EQ(r.exit_code, kTimeoutExitCode);
  EXPECT_LT(Since(t0), params_.grace_s + params_.term_wait_s + 2.0);
  EXPECT_NE(err_.str().find("the world is stopped (SIGSTOP) and every other process has ended"),
            std::string::npos)
      << err_.str();
  EXPECT_NE(err_.str().find("world (pid " + std::to_string(world.pid()) +
                            ") stopped (SIGSTOP), still running when the run was stopped: "
                            "SIGTERM; exit 143"),
            std::string::npos)
      << err_.str();
}

TEST_F(SupervisorTest, ACrashedMemberIsNamedWithItsSignal) {
  Team team;
  Start(team, "world", "sleep 0.3", Role::kLead);
  Process& robot = Start(team, "robot_2", "kill -SEGV $$", Role::kMember);
  const SupervisionResult r = Run(team);
  EXPECT_EQ(r.exit_code, 0);  // the world decides the run
  EXPECT_EQ(Summary(r), "world: exit 0|robot_2: exit 139 (killed by SIGSEGV)|");
  EXPECT_NE(
      err_.str().find("run_scenario: robot_2: killed by SIGSEGV (pid " +
                      std::to_string(robot.pid()) + ", exit 139, no core dumped: ulimit -c 0)"),
      std::string::npos)
      << err_.str();
}

TEST_F(SupervisorTest, ACrashedLeadGivesExit139) {
  Team team;
  Start(team, "world", "kill -SEGV $$", Role::kLead);
  const SupervisionResult r = Run(team);
  EXPECT_EQ(r.exit_code, 139);
  EXPECT_EQ(Summary(r), "world: exit 139 (killed by SIGSEGV)|");
}

TEST_F(SupervisorTest, ABystanderIsStoppedOnceTheRunIsOver) {
  Team team;
  Start(team, "view", "exec sleep 100", Role::kBystander);
  Start(team, "world", "sleep 0.1", Role::kLead);
  const auto t0 = Clock::now();
  const SupervisionResult r = Run(team);
  EXPECT_EQ(Summary(r), "world: exit 0|view: stopped (143)|");
  // Nothing waits for a bystander to end by itself.
  EXPECT_LT(Since(t0), 0.1 + params_.grace_s + 1.5);
}

TEST_F(SupervisorTest, CtrlCStopsEveryProcessAndGivesExit130) {
  InstallInterruptHandlers();
  ClearInterrupt();
  Team team;
  Process& world = Start(team, "world", "exec sleep 100", Role::kLead);
  Start(team, "planner", "exec sleep 100", Role::kMember);
  Start(team, "robot_1", IgnoringTerm("ready", "INT"), Role::kMember);
  WaitReady("ready");
  std::thread ctrl_c([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    ::kill(::getpid(), SIGINT);
  });
  const auto t0 = Clock::now();
  const SupervisionResult r = Run(team);
  const double took = Since(t0);
  ctrl_c.join();
  signal(SIGINT, SIG_DFL);
  signal(SIGTERM, SIG_DFL);
  ClearInterrupt();
  EXPECT_EQ(r.cause, EndCause::kInterrupted);
  EXPECT_EQ(r.exit_code, kInterruptExitCode);
  EXPECT_NE(err_.str().find("run_scenario: interrupted"), std::string::npos);
  for (Process& p : team.processes()) {
    EXPECT_TRUE(p.Ended()) << p.name();
    EXPECT_EQ(::kill(p.pid(), 0), -1) << p.name() << " still exists";
  }
  EXPECT_EQ(world.TermSignal(), SIGTERM);
  EXPECT_EQ(team.processes()[2].TermSignal(), SIGKILL);  // it ignores SIGTERM: 1 s, then SIGKILL
  EXPECT_GE(took, 0.3 + 1.0);
  EXPECT_LT(took, 0.3 + 1.0 + 2.0);
}

TEST_F(SupervisorTest, TheTeamStopsWhatIsLeftWhenItGoes) {
  pid_t pid = 0;
  {
    Team team;
    pid = Start(team, "world", IgnoringTerm("ready"), Role::kLead).pid();
    WaitReady("ready");
  }
  EXPECT_EQ(::kill(pid, 0), -1);
}

TEST_F(SupervisorTest, AProgramThatCannotBeExecutedEndsWith127) {
  Team team;
  team.Start({"world", {"/nonexistent/world_node"}, {}, logs_ + "/world.log", ""}, Role::kLead);
  const SupervisionResult r = Run(team);
  EXPECT_EQ(r.exit_code, 127);
}

TEST_F(SupervisorTest, TheProcessGetsItsEnvironmentAndItsLog) {
  Team team;
  team.Start({"world",
              {"sh", "-c", "echo \"$FORMATION_X\"; echo err >&2"},
              {"FORMATION_X=42"},
              logs_ + "/world.log",
              ""},
             Role::kLead);
  Run(team);
  std::ifstream log(logs_ + "/world.log");
  std::stringstream text;
  text << log.rdbuf();
  EXPECT_EQ(text.str(), "42\nerr\n");
}

}  // namespace
}  // namespace formation::launch
