#include "formation_transport/convert.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>

#include "formation_transport/rejection_log.hpp"

namespace formation::transport {
namespace {

bool AllFinite(std::initializer_list<double> values) {
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

}  // namespace

formation_msgs_Mission MissionFromScenario(const Scenario& s,
                                           std::vector<formation_msgs_Waypoint>& waypoints) {
  const CentreLaw& law = s.navigation.centre_law;
  waypoints.clear();
  for (const Vec2& w : law.waypoints_m) waypoints.push_back({w.x(), w.y()});
  formation_msgs_Mission m{};
  m.valid_from_step = 0;
  m.alpha_m = s.navigation.formation.alpha_m;
  m.k_sk = s.navigation.formation.k_sk;
  m.k_r = s.navigation.formation.k_r;
  m.law_kind = static_cast<std::uint8_t>(law.kind);
  m.force_x_N = law.force_N.x();
  m.force_y_N = law.force_N.y();
  m.amplitude_N = law.amplitude_N;
  m.length_m = law.length_m;
  m.waypoint_gain_Npm = law.waypoint_gain_Npm;
  m.max_force_N = law.max_force_N;
  m.waypoint_tolerance_m = law.waypoint_tolerance_m;
  m.waypoints._maximum = static_cast<std::uint32_t>(waypoints.size());
  m.waypoints._length = static_cast<std::uint32_t>(waypoints.size());
  m.waypoints._buffer = waypoints.data();
  m.waypoints._release = false;
  m.centre_x0_m = s.centre_initial.p_m.x();
  m.centre_y0_m = s.centre_initial.p_m.y();
  return m;
}

void ApplyMission(const formation_msgs_Mission& m, NavigationModel& model, CentreState& centre) {
  model.formation = {m.alpha_m, m.k_sk, m.k_r};
  CentreLaw& law = model.centre_law;
  law.kind = static_cast<CentreLawKind>(m.law_kind);
  law.force_N = Vec2(m.force_x_N, m.force_y_N);
  law.amplitude_N = m.amplitude_N;
  law.length_m = m.length_m;
  law.waypoint_gain_Npm = m.waypoint_gain_Npm;
  law.max_force_N = m.max_force_N;
  law.waypoint_tolerance_m = m.waypoint_tolerance_m;
  law.waypoints_m.clear();
  for (std::uint32_t i = 0; i < m.waypoints._length; ++i) {
    law.waypoints_m.emplace_back(m.waypoints._buffer[i].x_m, m.waypoints._buffer[i].y_m);
  }
  centre = CentreState{};
  centre.p_m = Vec2(m.centre_x0_m, m.centre_y0_m);
}

formation_msgs_ObstacleSet ObstacleSetFromScenario(const Scenario& s,
                                                   std::vector<formation_msgs_Obstacle>& storage) {
  storage.clear();
  for (const Obstacle& o : s.navigation.obstacles) {
    storage.push_back({o.id, static_cast<std::uint8_t>(o.shape), o.centre_m.x(), o.centre_m.y(),
                       o.half_extent_m.x(), o.half_extent_m.y(), o.radius_m, o.influence_m});
  }
  formation_msgs_ObstacleSet set{};
  set.obstacles._maximum = static_cast<std::uint32_t>(storage.size());
  set.obstacles._length = static_cast<std::uint32_t>(storage.size());
  set.obstacles._buffer = storage.data();
  set.obstacles._release = false;
  return set;
}

std::vector<Obstacle> ObstaclesFromMessage(const formation_msgs_ObstacleSet& set) {
  std::vector<Obstacle> out;
  for (std::uint32_t i = 0; i < set.obstacles._length; ++i) {
    const formation_msgs_Obstacle& m = set.obstacles._buffer[i];
    Obstacle o;
    o.id = m.id;
    o.shape = static_cast<ObstacleShape>(m.shape);
    o.centre_m = Vec2(m.centre_x_m, m.centre_y_m);
    o.half_extent_m = Vec2(m.half_x_m, m.half_y_m);
    o.radius_m = m.radius_m;
    o.influence_m = m.influence_m;
    out.push_back(o);
  }
  return out;
}

std::uint16_t InsideMask(const NavigationModel& model, const AgentState& agent) {
  std::uint16_t mask = 0;
  for (size_t j = 0; j < model.obstacles.size(); ++j) {
    if (agent.contacts[j].phase == ZonePhase::kInside) mask |= static_cast<std::uint16_t>(1u << j);
  }
  return mask;
}

formation_msgs_RobotOutput MakeRobotOutput(int robot_id, long long step, double time_s,
                                           const AgentState& agent, const CentreState& centre,
                                           const NavigationModel& model,
                                           const OnboardOutput* onboard) {
  formation_msgs_RobotOutput o{};
  o.robot_id = robot_id;
  o.step = step;
  o.time_s = time_s;
  o.nav_x_m = agent.p_m.x();
  o.nav_y_m = agent.p_m.y();
  o.nav_vx_mps = agent.v_mps.x();
  o.nav_vy_mps = agent.v_mps.y();
  o.centre_x_m = centre.p_m.x();
  o.centre_y_m = centre.p_m.y();
  o.centre_vx_mps = centre.v_mps.x();
  o.centre_vy_mps = centre.v_mps.y();
  o.waypoint_index = centre.waypoint_index;
  o.zone_phase = static_cast<std::uint8_t>(HighestZonePhase(model, agent));
  o.inside_mask = InsideMask(model, agent);
  if (onboard) {
    o.mode = static_cast<std::uint8_t>(onboard->tracking.mode);
    o.ref_x_m = onboard->reference.x_m;
    o.ref_y_m = onboard->reference.y_m;
    o.ref_theta_rad = onboard->reference.theta_rad;
    o.rho_e_m = onboard->tracking.rho_e_m;
    o.phi_e_rad = onboard->tracking.phi_e_rad;
    o.theta_e_rad = onboard->tracking.theta_e_rad;
    o.tau_left_Nm = onboard->tracking.torques.left_Nm;
    o.tau_right_Nm = onboard->tracking.torques.right_Nm;
    o.batch_started = onboard->batch_started;
  }
  return o;
}

ContentVerdict CheckRobotOutput(const formation_msgs_RobotOutput& o, bool finite) {
  if (o.robot_id < 0 || o.robot_id > kMaxRobotId) return Malformed("robot id out of range");
  if (finite && !AllFinite({o.time_s, o.nav_x_m, o.nav_y_m, o.nav_vx_mps, o.nav_vy_mps,
                            o.centre_x_m, o.centre_y_m, o.centre_vx_mps, o.centre_vy_mps, o.ref_x_m,
                            o.ref_y_m, o.ref_theta_rad, o.rho_e_m, o.phi_e_rad, o.theta_e_rad,
                            o.tau_left_Nm, o.tau_right_Nm})) {
    return NonFinite();
  }
  if (o.zone_phase > 2 || o.mode > 2) return Malformed("enumeration out of range");
  return kValidContent;
}

ContentVerdict CheckWorldTick(const formation_msgs_WorldTick& t, bool finite) {
  if (t.step < 0) return Malformed("negative step");
  if (!std::isfinite(t.time_s))
    return Malformed("non-finite time");  // k * dt: never from the world
  if (t.robots._length > static_cast<std::uint32_t>(kMaxRobots))
    return Malformed("too many robots");
  if (t.relayed._length > static_cast<std::uint32_t>(kMaxRobots))
    return Malformed("too many relayed states");
  if (!finite) return kValidContent;
  for (std::uint32_t i = 0; i < t.robots._length; ++i) {
    const formation_msgs_RobotPose& p = t.robots._buffer[i];
    if (!AllFinite({p.x_m, p.y_m, p.theta_rad, p.v_mps, p.omega_radps}))
      return NonFinite("non-finite pose");
  }
  for (std::uint32_t i = 0; i < t.relayed._length; ++i) {
    const formation_msgs_RelayedState& r = t.relayed._buffer[i];
    if (!AllFinite({r.nav_x_m, r.nav_y_m, r.nav_vx_mps, r.nav_vy_mps})) {
      return NonFinite("non-finite relayed state");
    }
  }
  return kValidContent;
}

ContentVerdict CheckRelayedStates(const formation_msgs_WorldTick& t,
                                  std::span<const int> sorted_ids) {
  if (t.relayed._length == 0) return kValidContent;
  // Per-thread marks, one per scenario robot, reused from tick to tick (a
  // robot checks every tick on its receive thread: no allocation per tick).
  // A mark equal to this call's generation: that robot was seen in this call.
  thread_local std::vector<std::uint64_t> relayed_mark, active_mark;
  thread_local std::uint64_t generation = 0;
  if (relayed_mark.size() < sorted_ids.size()) {
    relayed_mark.assign(sorted_ids.size(), 0);
    active_mark.assign(sorted_ids.size(), 0);
  }
  ++generation;
  // Ids 0..N-1 (or any run of consecutive distinct ids): the index is the
  // offset from the first.
  const long long first = sorted_ids.empty() ? 0 : sorted_ids.front();
  const auto count = static_cast<long long>(sorted_ids.size());
  const bool consecutive = sorted_ids.empty() || sorted_ids.back() - first + 1 == count;
  const auto index_of = [&](int id) -> std::ptrdiff_t {
    if (consecutive) {
      const long long offset = id - first;
      return offset >= 0 && offset < count ? static_cast<std::ptrdiff_t>(offset) : -1;
    }
    const auto it = std::lower_bound(sorted_ids.begin(), sorted_ids.end(), id);
    return it != sorted_ids.end() && *it == id ? it - sorted_ids.begin() : -1;
  };
  for (std::uint32_t i = 0; i < t.relayed._length; ++i) {
    const formation_msgs_RelayedState& r = t.relayed._buffer[i];
    const std::ptrdiff_t j = index_of(r.robot_id);
    if (j < 0) return Malformed("relayed state of an unknown robot");
    if (relayed_mark[j] == generation) return Malformed("relayed state twice");
    relayed_mark[j] = generation;
    if (r.step != t.step - 1) return Malformed("relayed state of another step");
  }
  // The relayed robots (distinct, known) must be exactly the active ones.
  std::uint32_t distinct_active = 0;
  for (std::uint32_t i = 0; i < t.robots._length; ++i) {
    if (!t.robots._buffer[i].active) continue;
    const std::ptrdiff_t j = index_of(t.robots._buffer[i].robot_id);
    if (j < 0 || relayed_mark[j] != generation) {
      return Malformed("relayed states not those of the active robots");
    }
    if (active_mark[j] != generation) ++distinct_active;
    active_mark[j] = generation;
  }
  if (distinct_active != t.relayed._length)
    return Malformed("relayed states not those of the active robots");
  return kValidContent;
}

ContentVerdict CheckMission(const formation_msgs_Mission& m) {
  if (!AllFinite({m.alpha_m, m.k_sk, m.k_r, m.force_x_N, m.force_y_N, m.amplitude_N, m.length_m,
                  m.waypoint_gain_Npm, m.max_force_N, m.waypoint_tolerance_m, m.centre_x0_m,
                  m.centre_y0_m})) {
    return NonFinite();
  }
  if (m.alpha_m <= 0.0 || m.k_sk <= 0.0 || m.k_r < 0.0)
    return Malformed("formation parameters out of range");
  if (m.law_kind > 3) return Malformed("unknown centre law");
  if (m.law_kind == 2 && m.length_m <= 0.0) return Malformed("sinusoid length must be > 0");
  if (m.law_kind == 3 && m.waypoints._length == 0)
    return Malformed("waypoint law without waypoints");
  for (std::uint32_t i = 0; i < m.waypoints._length; ++i) {
    if (!AllFinite({m.waypoints._buffer[i].x_m, m.waypoints._buffer[i].y_m})) {
      return NonFinite("non-finite waypoint");
    }
  }
  return kValidContent;
}

ContentVerdict CheckObstacleSet(const formation_msgs_ObstacleSet& set) {
  if (set.obstacles._length > static_cast<std::uint32_t>(kMaxObstacles))
    return Malformed("too many obstacles");
  for (std::uint32_t i = 0; i < set.obstacles._length; ++i) {
    const formation_msgs_Obstacle& o = set.obstacles._buffer[i];
    if (!AllFinite(
            {o.centre_x_m, o.centre_y_m, o.half_x_m, o.half_y_m, o.radius_m, o.influence_m})) {
      return NonFinite("non-finite obstacle");
    }
    if (o.shape > 1 || o.influence_m <= 0.0) return Malformed("obstacle out of range");
  }
  return kValidContent;
}

MemberSample SampleFromOutputs(int robot_id, const RobotState& pose,
                               const formation_msgs_RobotOutput& prev,
                               const formation_msgs_RobotOutput& now) {
  MemberSample m;
  m.robot_id = robot_id;
  m.pose = pose;
  m.nav = PeerFromOutput(prev);
  m.centre_m = Vec2(prev.centre_x_m, prev.centre_y_m);
  m.zone_phase = prev.zone_phase;
  m.out.reference.x_m = now.ref_x_m;
  m.out.reference.y_m = now.ref_y_m;
  m.out.reference.theta_rad = now.ref_theta_rad;
  m.out.tracking.mode = static_cast<TrackingMode>(now.mode);
  m.out.tracking.rho_e_m = now.rho_e_m;
  m.out.tracking.phi_e_rad = now.phi_e_rad;
  m.out.tracking.theta_e_rad = now.theta_e_rad;
  m.out.tracking.torques = {now.tau_left_Nm, now.tau_right_Nm};
  return m;
}

void AppendOutputEvents(const NavigationModel& model, bool with_modes, long long k, int robot_id,
                        const formation_msgs_RobotOutput& prev,
                        const formation_msgs_RobotOutput& now, std::vector<TeamEvent>& events) {
  for (size_t j = 0; j < model.obstacles.size(); ++j) {
    const unsigned bit = 1u << j;
    const bool was_inside = (prev.inside_mask & bit) != 0;
    const bool is_inside = (now.inside_mask & bit) != 0;
    if (was_inside == is_inside) continue;
    TeamEvent e;
    e.kind = is_inside ? TeamEvent::Kind::kZoneEntered : TeamEvent::Kind::kZoneLeft;
    e.step = k;
    e.robot_id = robot_id;
    e.obstacle_id = model.obstacles[j].id;
    events.push_back(e);
  }
  if (with_modes && k > 0 && now.mode != prev.mode) {
    TeamEvent e;
    e.kind = TeamEvent::Kind::kModeSwitch;
    e.step = k;
    e.robot_id = robot_id;
    e.from_mode = prev.mode;
    e.to_mode = now.mode;
    events.push_back(e);
  }
}

}  // namespace formation::transport
