#include "run_control.hpp"

#include <spdlog/spdlog.h>

#include <thread>

#include "formation_runtime/node_runtime.hpp"
#include "formation_transport/run_control_topic.hpp"

namespace formation::world {

namespace tp = formation::transport;

namespace runtime = formation::runtime;

namespace dds = formation::dds;

void RunClock::Apply(const formation_msgs_RunControl& c) {
  const bool was_paused = paused_;
  paused_ = c.paused;
  if (c.steps > steps_seen_ && paused_) steps_left_ += c.steps - steps_seen_;
  steps_seen_ = c.steps;
  if (!paused_) steps_left_ = 0;
  const double pace = c.pace < 0 ? -1.0 : c.pace;
  if (pace != requested_pace_) {
    requested_pace_ = pace;
    rebase_ = true;
  }
  if (was_paused && !paused_) rebase_ = true;
}

bool RunClock::Hold(long long k) {
  if (!paused_) return false;
  if (steps_left_ > 0) {
    --steps_left_;
    rebase_ = true;
    return false;
  }
  held_ = true;
  held_step_ = k;
  return true;
}

bool RunClock::Release() {
  if (!held_) return false;
  if (paused_) {
    if (steps_left_ == 0) return false;
    --steps_left_;
  }
  held_ = false;
  rebase_ = true;
  return true;
}

RunClock::Clock::time_point RunClock::Due(long long k, Clock::time_point now) {
  if (rebase_) {
    rebase_ = false;
    base_step_ = k;
    base_wall_ = now;
  }
  const double p = pace();
  if (p <= 0) return now;
  return base_wall_ + std::chrono::duration_cast<Clock::duration>(
                          std::chrono::duration<double>((k - base_step_) * dt_s_ / p));
}

RunControl::RunControl(const dds::Participant& participant, tp::Barrier& barrier,
                       tp::RejectionLog& log, double dt_s, double own_pace, bool enabled)
    : enabled_(enabled),
      barrier_(barrier),
      topic_(tp::MakeTopic<formation_msgs_RunControl>(participant)),
      reader_(participant, topic_, tp::qos::RunControlReader(), 4),
      admission_(nodes::topic_rules::kRunControlAtWorld, log),
      clock_(dt_s, own_pace) {
  // A bridge may be restarted: a new one takes the name over once the old
  // one has left the domain.
  barrier_.AllowRebind(std::string(tp::kBridgeNode));
}

void RunControl::Take() {
  if (!enabled_) return;
  reader_.Take([&](const formation_msgs_RunControl& c, const dds_sample_info_t& info) {
    if (!info.valid_data) return;
    if (const std::string why = tp::CheckRunControl(c); !why.empty()) {
      admission_.Reject(why);
      return;
    }
    const nodes::Source from =
        nodes::Classify(directory_.Lookup(reader_.Handle(), info.publication_handle),
                        barrier_.Owner(std::string(tp::kBridgeNode)));
    if (admission_.Data(from, info.publication_handle, 0, 0, 0, "run control") !=
        nodes::Verdict::kAccept)
      return;
    const bool was_paused = clock_.paused();
    const double was_pace = clock_.pace();
    clock_.Apply(c);
    if (clock_.paused() != was_paused) {
      spdlog::info("run control: {}", clock_.paused() ? "paused" : "resumed");
    }
    if (clock_.pace() != was_pace) spdlog::info("run control: pace {}", clock_.pace());
  });
}

bool RunControl::Holds(long long k) {
  Take();
  if (!clock_.Hold(k)) return false;
  last_repeat_ = Clock::now();
  return true;
}

std::optional<long long> RunControl::Released() {
  barrier_.Poll();  // a bridge that announced itself during the hold
  Take();
  if (!clock_.Release()) return std::nullopt;
  return clock_.held_step();
}

bool RunControl::RepeatDue() {
  const Clock::time_point now = Clock::now();
  if (now - last_repeat_ < runtime::timing::kRepeatAfter) return false;
  last_repeat_ = now;
  return true;
}

void RunControl::WaitForPace(long long k) {
  Take();
  const Clock::time_point now = Clock::now();
  const Clock::time_point due = clock_.Due(k, now);
  if (due > now) std::this_thread::sleep_until(due);
}

}  // namespace formation::world
