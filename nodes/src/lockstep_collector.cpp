#include "formation_nodes/lockstep_collector.hpp"

#include <stdexcept>
#include <string>

#include "formation_transport/convert.hpp"

namespace formation::nodes {
namespace tp = formation::transport;

void RecordStep(io::RunRecorder& recorder, const StepRecord& record) {
  recorder.RecordEvents(record.events);
  if (record.has_navigation_sample) {
    recorder.AddSample(record.navigation_step, record.rows, record.team);
  } else {
    recorder.RecordRobotSample(record.step, record.samples);
  }
}

LockstepCollector::LockstepCollector(const Scenario& scenario, Options options)
    : scenario_(scenario), options_(options) {
  for (const RobotSpec& r : scenario.robots) {
    RobotSlot slot;
    slot.robot_id = r.id;
    slot.pose.x_m = r.position_m.x();
    slot.pose.y_m = r.position_m.y();
    slot.pose.theta_rad = r.heading_rad;
    // The exchange at sample 0: every agent at rest at its initial position.
    slot.prev = tp::MakeRobotOutput(r.id, -1, 0.0, MakeAgentState(r.position_m),
                                    scenario.centre_initial, scenario.navigation, nullptr);
    slot_of_id_.emplace(r.id, slots_.size());
    slots_.push_back(slot);
  }
}

void LockstepCollector::InitialSample(StepRecord& record) const {
  record.events.clear();
  record.samples.clear();
  record.lost.clear();
  record.step = -1;
  record.has_navigation_sample = !robots_kind();
  if (record.has_navigation_sample) NavigationSample(0, record);
}

void LockstepCollector::BeginStep(long long k, std::vector<TeamEvent>& events) {
  k_ = k;
  finished_ = false;
  ApplyScheduledFaults(scenario_, k, std::span(slots_), events);
}

void LockstepCollector::TickPoses(std::vector<formation_msgs_RobotPose>& poses) const {
  poses.resize(slots_.size());
  for (size_t i = 0; i < slots_.size(); ++i) {
    const RobotSlot& s = slots_[i];
    poses[i] = {s.robot_id,       s.active,     s.pose.x_m,        s.pose.y_m,
                s.pose.theta_rad, s.pose.v_mps, s.pose.omega_radps};
  }
}

void LockstepCollector::TickRelay(std::vector<formation_msgs_RelayedState>& relayed) const {
  relayed.clear();
  for (const RobotSlot& s : slots_) {
    if (s.active) relayed.push_back(tp::RelayedFromOutput(s.prev));
  }
}

void LockstepCollector::SetPose(int robot_id, const RobotState& pose) {
  Slot(robot_id).pose = pose;
}

const RobotSlot* LockstepCollector::Find(int robot_id) const {
  const auto it = slot_of_id_.find(robot_id);
  return it == slot_of_id_.end() ? nullptr : &slots_[it->second];
}

RobotSlot& LockstepCollector::Slot(int robot_id) {
  const auto it = slot_of_id_.find(robot_id);
  if (it == slot_of_id_.end()) {
    throw std::out_of_range("no robot " + std::to_string(robot_id) + " in the scenario");
  }
  return slots_[it->second];
}

LockstepCollector::Taken LockstepCollector::Accept(const formation_msgs_RobotOutput& out,
                                                   Clock::time_point now) {
  RobotSlot& s = Slot(out.robot_id);
  s.last_heard = now;
  if (out.step == k_) {
    if (s.has_output || finished_) return Taken::kRepeat;  // a robot may repeat its output
    s.now = out;
    s.has_output = true;
    return Taken::kAnswer;
  }
  if (out.step < k_) {
    if (!options_.realtime) return Taken::kRepeat;
    ++s.late_samples;
    return Taken::kLate;
  }
  ++s.rejected_samples;  // from the future: not ours to use
  return Taken::kFuture;
}

void LockstepCollector::CountRejected(int robot_id) {
  ++Slot(robot_id).rejected_samples;
}

std::optional<LostRobot> LockstepCollector::WriterGone(int robot_id, Clock::time_point now) {
  RobotSlot& s = Slot(robot_id);
  if (!s.active) return std::nullopt;
  // A robot that has answered this step may leave before the others did
  // (e.g. after its last sample, while another robot's output is still
  // being retransmitted): it leaves after this step.
  if (s.has_output) {
    s.leaves_after_step = true;
    return std::nullopt;
  }
  return LoseSlot(k_, s, now);
}

LostRobot LockstepCollector::Lose(int robot_id, Clock::time_point now) {
  return LoseSlot(k_, Slot(robot_id), now);
}

LostRobot LockstepCollector::LoseSlot(long long k, RobotSlot& s, Clock::time_point now) {
  s.active = false;
  s.has_output = false;
  s.pose.v_mps = 0.0;
  s.pose.omega_radps = 0.0;
  const double latency_s = s.last_heard == Clock::time_point{}
                               ? 0.0
                               : std::chrono::duration<double>(now - s.last_heard).count();
  lost_.push_back({s.robot_id, k, latency_s});
  return lost_.back();
}

bool LockstepCollector::AllAnswered() const {
  for (const RobotSlot& s : slots_) {
    if (s.active && !s.has_output) return false;
  }
  return true;
}

std::vector<int> LockstepCollector::Silent() const {
  std::vector<int> ids;
  for (const RobotSlot& s : slots_) {
    if (s.active && !s.has_output) ids.push_back(s.robot_id);
  }
  return ids;
}

bool LockstepCollector::HoldSlot(RobotSlot& s) {
  if (!s.active || s.has_output) return false;
  ++s.late_samples;
  s.now = s.prev;  // hold the last command
  s.has_output = true;
  return true;
}

int LockstepCollector::HoldMissing() {
  int held = 0;
  for (RobotSlot& s : slots_) held += HoldSlot(s) ? 1 : 0;
  return held;
}

bool LockstepCollector::Hold(int robot_id) {
  return HoldSlot(Slot(robot_id));
}

void LockstepCollector::NavigationSample(long long k, StepRecord& record) const {
  // Sample k of a navigation team holds the navigation states after step k-1.
  record.navigation_step = k;
  record.rows.clear();
  record.team.clear();
  for (const RobotSlot& s : slots_) {
    if (!s.active) continue;
    record.team.push_back(tp::PeerFromOutput(s.prev));
    record.rows.push_back(io::NavigationRow(
        static_cast<double>(k) * scenario_.navigation.sample_time_s, record.team.back(),
        Vec2(s.prev.centre_x_m, s.prev.centre_y_m), s.prev.zone_phase));
  }
}

void LockstepCollector::FinishStep(StepRecord& record, Clock::time_point now) {
  const long long k = k_;
  const double t_s = static_cast<double>(k) * scenario_.navigation.sample_time_s;
  record.step = k;
  record.events.clear();
  record.samples.clear();
  record.lost.clear();
  record.has_navigation_sample = !robots_kind();
  // Stage 4: the step's events (as StepTeam / StepRobotTeam emit them) and,
  // for robot teams, its sample.
  bool batch_logged = false;
  for (const RobotSlot& s : slots_) {
    if (!s.active || !s.has_output) continue;
    tp::AppendOutputEvents(scenario_.navigation, robots_kind(), k, s.robot_id, s.prev, s.now,
                           record.events);
    if (!robots_kind()) continue;
    AppendBatchStart(k, s.now.batch_started, batch_logged, record.events);
    record.samples.push_back(tp::SampleFromOutputs(s.robot_id, s.pose, s.prev, s.now));
  }
  // Stage 5: the dynamics of every active robot to t_{k+1}.
  if (robots_kind() && options_.integrate) {
    for (RobotSlot& s : slots_) {
      if (!s.active) continue;
      s.pose = IntegrateRobot(scenario_, s.robot_id, s.pose,
                              {s.now.tau_left_Nm, s.now.tau_right_Nm}, t_s);
    }
  }
  // Stage 6: this step's outputs become the exchange of the next.
  for (RobotSlot& s : slots_) {
    if (s.has_output) s.prev = s.now;
    s.has_output = false;
    if (s.leaves_after_step && s.active && k + 1 < scenario_.StepCount()) {
      record.lost.push_back(LoseSlot(k + 1, s, now));
    }
    s.leaves_after_step = false;
  }
  if (record.has_navigation_sample) NavigationSample(k + 1, record);
  finished_ = true;
}

}  // namespace formation::nodes
