// The world's side of the lockstep protocol, without DDS: per sample k it
// applies the scheduled faults, gives the poses of tick k, collects every
// active robot's output of step k (in any order; repeats ignored), handles
// robots that leave or are lost, and finishes the step into what the
// simulator would record for it, integrating the robots' dynamics.
// world_node feeds it from DDS; formation_spy rebuild from a recording.
//
// Per sample k (README.md, "Clocks"):
//   BeginStep(k)        scheduled faults (robot_left events)
//   TickPoses()         tick k: every robot's true pose and active flag
//   TickRelay()         exchange relay: tick k's states of step k-1
//   Accept(output)...   until AllAnswered() (or real time: HoldMissing())
//   FinishStep(record)  events and sample k (navigation: sample k+1), then
//                       the dynamics to t_{k+1}; outputs k become the
//                       exchange of step k+1
#pragma once

#include <chrono>
#include <optional>
#include <unordered_map>
#include <vector>

#include "formation.h"
#include "formation/team.hpp"
#include "formation_io/run_recorder.hpp"

namespace formation::nodes {

using Clock = std::chrono::steady_clock;

/// What the world knows about one robot.
struct RobotSlot {
  int robot_id = 0;
  bool active = true;
  RobotState pose;                    ///< true state at the current sample
  bool has_output = false;            ///< output of the current step received
  formation_msgs_RobotOutput now{};   ///< output of the current step
  formation_msgs_RobotOutput prev{};  ///< output of the previous step (or the initial state)
  Clock::time_point last_heard{};     ///< when its last output was accepted (zero: never)
  long long late_samples = 0;         ///< real time: outputs that missed their tick
  long long rejected_samples = 0;     ///< failed validation or came from the future
  bool leaves_after_step = false;     ///< its writer left after it answered the current step
};

/// A robot the world stopped waiting for: its writer was lost.
struct LostRobot {
  int robot_id = 0;
  long long step = 0;      ///< the sample at which it left
  double latency_s = 0.0;  ///< since its last accepted output (0: never heard)
};

/// What finishing a step gives to record (buffers reused from step to step).
struct StepRecord {
  long long step = 0;                  ///< the step finished
  std::vector<TeamEvent> events;       ///< its zone, mode and batch-start events, simulator order
  std::vector<MemberSample> samples;   ///< robot teams: sample `step`, ascending id
  bool has_navigation_sample = false;  ///< navigation teams: rows and team below are a sample
  long long navigation_step = 0;       ///< which sample: step + 1 (0 for the initial one)
  std::vector<io::TrajectoryRow> rows;
  std::vector<PeerState> team;
  std::vector<LostRobot> lost;  ///< robots that left after answering: lost at step + 1
};

/// Records a finished step: its events, then its sample (robot teams) or
/// the navigation sample it completes. Lost robots are the caller's (their
/// events say how the loss was detected).
void RecordStep(io::RunRecorder& recorder, const StepRecord& record);

class LockstepCollector {
 public:
  struct Options {
    bool realtime = false;  ///< a missing output is held (late), an old one counted late
    bool integrate = true;  ///< FinishStep integrates the dynamics (false: poses are given)
  };
  LockstepCollector(const Scenario& scenario, Options options);

  /// Navigation teams: sample 0, the initial states (nothing for robot teams).
  void InitialSample(StepRecord& record) const;

  /// Stage 1 of step k: the scheduled faults due at k; appends robot_left.
  void BeginStep(long long k, std::vector<TeamEvent>& events);
  long long step() const { return k_; }

  /// Tick k's content: every robot's pose and active flag, scenario order.
  void TickPoses(std::vector<formation_msgs_RobotPose>& poses) const;
  /// Tick k's relayed states (exchange relay): the navigation state of step
  /// k-1 of every active robot, scenario order — its output of step k-1 as
  /// accepted from its own writer (at k = 0 its initial state, step -1).
  void TickRelay(std::vector<formation_msgs_RelayedState>& relayed) const;
  /// Sets a robot's true pose (a rebuild takes the poses from the ticks).
  void SetPose(int robot_id, const RobotState& pose);

  /// The robot with this id, or null (not in the scenario).
  const RobotSlot* Find(int robot_id) const;

  enum class Taken {
    kAnswer,  ///< its output of the current step, now held
    kRepeat,  ///< an output already held, or an old one (lockstep: a repeat)
    kLate,    ///< real time: an output of a past step (counted late)
    kFuture,  ///< of a step not collected yet: not used (counted rejected)
  };
  /// An output accepted from the robot's own writer, its content checked;
  /// `out.robot_id` must be known (Find).
  Taken Accept(const formation_msgs_RobotOutput& out, Clock::time_point now);
  /// Counts an output of a known robot that failed validation.
  void CountRejected(int robot_id);

  /// The robot's own writer is gone (or its instance not alive). One that
  /// has answered the current step leaves after it (FinishStep); one that
  /// has not is lost now (returned). Nothing for an inactive robot.
  std::optional<LostRobot> WriterGone(int robot_id, Clock::time_point now);
  /// The robot is lost now, whether or not it answered (a rebuild knows).
  LostRobot Lose(int robot_id, Clock::time_point now);

  /// Every active robot has answered the current step.
  bool AllAnswered() const;
  /// The active robots that have not answered, ascending id.
  std::vector<int> Silent() const;
  /// Real time, at the deadline: a robot that has not answered keeps its
  /// last command and is counted late. Returns how many.
  int HoldMissing();
  /// The same for one robot; false if it is inactive or has answered.
  bool Hold(int robot_id);

  /// Stages 4-6 of the current step: its events and sample into `record`,
  /// the dynamics of every active robot to t_{k+1} (with `integrate`), and
  /// the outputs of step k as the exchange of step k+1.
  void FinishStep(StepRecord& record, Clock::time_point now);

  const std::vector<RobotSlot>& slots() const { return slots_; }
  const std::vector<LostRobot>& lost() const { return lost_; }

 private:
  RobotSlot& Slot(int robot_id);
  LostRobot LoseSlot(long long k, RobotSlot& s, Clock::time_point now);
  static bool HoldSlot(RobotSlot& s);
  void NavigationSample(long long k, StepRecord& record) const;
  bool robots_kind() const { return scenario_.kind != ScenarioKind::kNavigation; }

  const Scenario& scenario_;
  Options options_;
  std::vector<RobotSlot> slots_;                     ///< scenario order (ascending id)
  std::unordered_map<int, std::size_t> slot_of_id_;  ///< robot id -> index in slots_
  std::vector<LostRobot> lost_;
  long long k_ = 0;  ///< the step being collected
  /// FinishStep(k_) done, BeginStep not yet: an output of step k_ taken in
  /// between (a robot's repeat while the world holds the run) is a repeat,
  /// not an answer for the next step.
  bool finished_ = false;
};

}  // namespace formation::nodes
