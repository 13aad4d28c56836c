// The world's side of the live view's run control (docs/viewer.md#run-control):
// pause, step one sample, resume and the pace of a lockstep run, as the
// bridge (formation_spy serve) asks on "formation/run_control".
//
// Holding never changes what is computed: the world only waits before it
// publishes the next tick, so the run's output is the same, bit for bit,
// with or without pauses. While it holds it repeats its last tick (which
// every robot has answered) so that the robots see a live world that is
// waiting, not a lost one.
#pragma once

#include <chrono>
#include <optional>

#include "formation.h"
#include "formation_dds/participant.hpp"
#include "formation_dds/reader.hpp"
#include "formation_dds/topic.hpp"
#include "formation_nodes/admission.hpp"
#include "formation_transport/barrier.hpp"
#include "formation_transport/hostile.hpp"
#include "formation_transport/rejection_log.hpp"

namespace formation::world {

/// The decisions, without DDS: which tick may go out when. One thread.
class RunClock {
 public:
  using Clock = std::chrono::steady_clock;

  /// dt_s: the sample time [s]; own_pace: the world's --pace (sim seconds
  /// per wall second, 0 unpaced), used until the bridge sets another.
  RunClock(double dt_s, double own_pace) : dt_s_(dt_s), own_pace_(own_pace) {}

  /// The bridge's latest state. Steps requested while not paused are
  /// dropped; a step count lower than the last one (a new bridge) starts
  /// counting again from it.
  void Apply(const formation_msgs_RunControl& control);
  /// Before tick k: true if the run holds there (paused, no step left;
  /// remembered as held_step()); a step left is used up and lets it go.
  bool Hold(long long k);
  /// While held: true once resumed or a step was requested (used up), and
  /// the hold ends.
  bool Release();
  bool held() const { return held_; }
  long long held_step() const { return held_step_; }
  bool paused() const { return paused_; }
  /// The pace in force [sim s per wall s]; 0: unpaced.
  double pace() const { return requested_pace_ < 0 ? own_pace_ : requested_pace_; }
  /// When tick k may be published at pace() (> 0): the wall time of the
  /// first tick after the start, a hold or a pace change, plus the sim
  /// time since then over the pace.
  Clock::time_point Due(long long k, Clock::time_point now);

 private:
  double dt_s_;
  double own_pace_;
  double requested_pace_ = -1;  ///< the bridge's pace; negative: own_pace_
  bool paused_ = false;
  long long steps_seen_ = 0;  ///< the bridge's step count in its last sample
  long long steps_left_ = 0;  ///< steps requested while paused, not used yet
  bool held_ = false;
  long long held_step_ = -1;
  bool rebase_ = true;  ///< the next Due() starts a new paced stretch
  long long base_step_ = 0;
  Clock::time_point base_wall_{};
};

/// RunClock fed from DDS: the run_control samples of the participant that
/// announced "bridge" on the barrier (others are counted as rejected).
class RunControl {
 public:
  using Clock = RunClock::Clock;

  /// enabled: false in a real-time run (nothing is held, the pace stays
  /// the world's own).
  RunControl(const dds::Participant& participant, transport::Barrier& barrier,
             transport::RejectionLog& log, double dt_s, double own_pace, bool enabled);

  /// Before tick k (lockstep, under the loop's lock): whether the run holds.
  bool Holds(long long k);
  /// While held (the node thread's watch): the step to publish once
  /// resumed or stepped, or none.
  std::optional<long long> Released();
  bool held() const { return clock_.held(); }
  /// While held: true once per timing::kRepeatAfter (repeat the last tick).
  bool RepeatDue();
  /// Sleeps until tick k is due at the pace in force (no sleep unpaced).
  void WaitForPace(long long k);

 private:
  void Take();

  bool enabled_;
  transport::Barrier& barrier_;
  dds::Topic<formation_msgs_RunControl> topic_;
  dds::Reader<formation_msgs_RunControl> reader_;
  transport::WriterDirectory directory_;
  nodes::Admission admission_;
  RunClock clock_;
  Clock::time_point last_repeat_{};
};

}  // namespace formation::world
