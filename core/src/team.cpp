#include "formation/team.hpp"

#include <cmath>

namespace formation {

long long FaultStep(const FaultSpec& fault, double sample_time_s) {
  // The small tolerance absorbs the rounding of time_s / dt for times that
  // are meant to be a whole number of samples (e.g. 7.5 s at 0.01 s).
  return static_cast<long long>(std::ceil(fault.time_s / sample_time_s - 1e-9));
}

TeamState MakeTeamState(const Scenario& scenario) {
  TeamState state;
  state.members.reserve(scenario.robots.size());
  for (const RobotSpec& robot : scenario.robots) {
    TeamMember m;
    m.robot_id = robot.id;
    m.agent = MakeAgentState(robot.position_m);
    m.centre = scenario.centre_initial;
    state.members.push_back(m);
  }
  state.exchange.reserve(scenario.robots.size());
  PublishExchange(state);
  return state;
}

void PublishExchange(TeamState& state) {
  state.exchange.clear();
  for (const TeamMember& m : state.members) {
    if (m.active) state.exchange.push_back({m.robot_id, m.agent.p_m, m.agent.v_mps});
  }
}

void StepTeam(const Scenario& scenario, TeamState& state, std::vector<TeamEvent>& events) {
  events.clear();
  const NavigationModel& model = scenario.navigation;

  // Stage 1: scheduled faults. A robot that leaves stops publishing, so it
  // drops out of this sample's exchange.
  bool membership_changed = false;
  for (const FaultSpec& fault : scenario.faults) {
    if (FaultStep(fault, model.sample_time_s) != state.step) continue;
    for (TeamMember& m : state.members) {
      if (m.robot_id == fault.robot_id && m.active) {
        m.active = false;
        membership_changed = true;
        events.push_back({TeamEvent::Kind::kRobotLeft, state.step, m.robot_id, -1});
      }
    }
  }
  if (membership_changed) PublishExchange(state);

  // Stage 2: every active robot steps on the exchange of this sample.
  for (TeamMember& m : state.members) {
    if (!m.active) continue;
    const auto before = m.agent.contacts;
    StepNavigation(model, m.robot_id, state.exchange, m.agent, m.centre);
    for (size_t j = 0; j < model.obstacles.size(); ++j) {
      const ZonePhase was = before[j].phase, now = m.agent.contacts[j].phase;
      if (was != ZonePhase::kInside && now == ZonePhase::kInside) {
        events.push_back({TeamEvent::Kind::kZoneEntered, state.step, m.robot_id,
                          model.obstacles[j].id});
      } else if (was == ZonePhase::kInside && now != ZonePhase::kInside) {
        events.push_back(
            {TeamEvent::Kind::kZoneLeft, state.step, m.robot_id, model.obstacles[j].id});
      }
    }
  }

  // Stage 3: the exchange at the start of the next sample.
  ++state.step;
  PublishExchange(state);
}

}  // namespace formation
