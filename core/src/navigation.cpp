// The navigation layer: the laws of Eqs. 1-7 (docs/model.md), the plain
// single-agent step built from them (StepNavigation, what a robot_node runs)
// and the fast team step (StepNavigationTeam, what the simulator runs),
// which gives every agent the bits of the plain step.
#include "formation/navigation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "formation/safety.hpp"
#include "repulsion.hpp"

namespace formation {

// ---------------------------------------------------------------------------
// Formation control (Eqs. 2-3)
// ---------------------------------------------------------------------------

namespace {

/// The peer sum of Eq. 3: sum over i != k of (p_k - p_i) / |p_k - p_i|^3,
/// in the order of `team`. A peer at the agent's own position has no
/// direction and is skipped. The SIMD lanes of repulsion.cpp reproduce
/// these operations exactly.
Vec2 PeerSum(std::span<const PeerState> team, int self_id, const Vec2& p_m) {
  Vec2 sum = Vec2::Zero();
  for (const PeerState& peer : team) {
    if (peer.robot_id == self_id) continue;
    const Vec2 d = p_m - peer.p_m;
    const double r2 = d.squaredNorm();
    if (r2 <= 0.0) continue;
    sum += d / (r2 * std::sqrt(r2));
  }
  return sum;
}

}  // namespace

Vec2 RepulsionForce(const FormationParams& formation, double charge_C, int self_id, const Vec2& p_m,
                    std::span<const PeerState> team) {
  // Eq. 3, with q_ki read as q_i: k_r q_k q_i (p_k - p_i) / |p_k - p_i|^3.
  return formation.k_r * charge_C * charge_C * PeerSum(team, self_id, p_m);
}

Vec2 AttractionForce(const FormationParams& formation, const Vec2& p_m, const Vec2& c_m) {
  // Eq. 2: -k_sk (p - c)(|p - c|^2 - alpha^2).
  const Vec2 d = p_m - c_m;
  return -formation.k_sk * (d.squaredNorm() - formation.alpha_m * formation.alpha_m) * d;
}

namespace {

/// f^FC from the peer sum of Eq. 3 (RepulsionForce's sum, before the gain).
Vec2 FormationForceFromSum(const FormationParams& formation, double charge_C, const Vec2& p_m,
                           const Vec2& c_m, const Vec2& repulsion_sum) {
  const Vec2 repulsion = formation.k_r * charge_C * charge_C * repulsion_sum;
  return repulsion + AttractionForce(formation, p_m, c_m);
}

}  // namespace

Vec2 FormationForce(const FormationParams& formation, double charge_C, int self_id, const Vec2& p_m,
                    const Vec2& c_m, std::span<const PeerState> team) {
  return FormationForceFromSum(formation, charge_C, p_m, c_m, PeerSum(team, self_id, p_m));
}

// ---------------------------------------------------------------------------
// Centre escape: the optional remedy for the centre-trapped end state
// (docs/model.md#remedy-centre-escape), not the paper
// ---------------------------------------------------------------------------

namespace {

/// The remedy's constants for one sample (they depend on the team size
/// through r*); inactive when the option is off, and then never evaluated.
struct CentreEscape {
  bool active = false;
  double radius_m = 0.0;  ///< radius_fraction r*(N)
  double force_N = 0.0;   ///< push at the centre
};

CentreEscape MakeCentreEscape(const NavigationModel& model, size_t team_size) {
  const CentreEscapeParams& e = model.centre_escape;
  if (!(e.gain > 0.0)) return {};
  const FormationParams& f = model.formation;
  const double r = EquilibriumRadius(f, model.agent.charge_C, static_cast<int>(team_size));
  return {true, e.radius_fraction * r, e.gain * f.k_sk * r * (r * r - f.alpha_m * f.alpha_m)};
}

/// Adds the push to f: away from the centre c, +x for an agent exactly at c.
void AddCentreEscape(const CentreEscape& e, const Vec2& p_m, const Vec2& c_m, Vec2& f) {
  if (!e.active) return;
  const double dx = p_m.x() - c_m.x(), dy = p_m.y() - c_m.y();
  const double s = std::sqrt(dx * dx + dy * dy);
  if (!(s < e.radius_m)) return;
  const double magnitude = e.force_N * (1.0 - s / e.radius_m);
  if (s > 0.0) {
    f += Vec2(magnitude * (dx / s), magnitude * (dy / s));
  } else {
    f += Vec2(magnitude, 0.0);
  }
}

}  // namespace

// ---------------------------------------------------------------------------
// Obstacle avoidance (Eq. 5, three phases: docs/model.md#eq-5-obstacle-avoidance)
// ---------------------------------------------------------------------------

Vec2 AvoidanceForce(const AvoidanceParams& avoidance, const Obstacle& obstacle,
                    const ObstacleContact& contact, double r_m, const Vec2& normal,
                    const Vec2& formation_force_N) {
  switch (contact.phase) {
    case ZonePhase::kNeverInside:
      return formation_force_N;
    case ZonePhase::kInside: {
      // f_entry + k_OA |f_entry| (1/r - 1/r_a) / r^2 * t, t = sigma * (-n_y, n_x).
      const Vec2 tangent = contact.sigma * Vec2(-normal.y(), normal.x());
      const double gain = avoidance.k_oa * contact.entry_force_N.norm() *
                          (1.0 / r_m - 1.0 / obstacle.influence_m) / (r_m * r_m);
      return contact.entry_force_N + gain * tangent;
    }
    case ZonePhase::kLeft: {
      // f_entry e^(-tau r) + f^FC (1 - e^(-tau r)).
      const double w = std::exp(-avoidance.tau_per_m * r_m);
      return w * contact.entry_force_N + (1.0 - w) * formation_force_N;
    }
  }
  return formation_force_N;
}

// ---------------------------------------------------------------------------
// Virtual centre (Eqs. 4, 6, 7)
// ---------------------------------------------------------------------------

TeamObstacleSummary SummariseTeam(const NavigationModel& model, std::span<const PeerState> team) {
  TeamObstacleSummary s;
  s.min_distance_m = std::numeric_limits<double>::infinity();
  if (team.empty()) return s;
  Vec2 sum = Vec2::Zero();
  for (const PeerState& peer : team) {
    sum += peer.p_m;
    for (const Obstacle& obstacle : model.obstacles) {
      const double r = std::max(DistanceToBoundary(obstacle, peer.p_m).distance_m,
                                model.avoidance.min_distance_m);
      if (r < s.min_distance_m) {
        s.min_distance_m = r;
        s.influence_m = obstacle.influence_m;
      }
    }
  }
  s.mean_position_m = sum / static_cast<double>(team.size());
  return s;
}

namespace {

/// The correction of Eq. 7 is on when the closest agent is within the
/// influence zone, with weight 1 - e^(-tau r_m). A function of the summary
/// alone, hence constant over a sample: StepNavigation evaluates it once
/// instead of at every RK4 stage (same bits).
struct CentreCorrection {
  bool active = false;
  double weight = 0.0;
};

CentreCorrection MakeCentreCorrection(const NavigationModel& model,
                                      const TeamObstacleSummary& summary) {
  if (!(summary.min_distance_m <= summary.influence_m)) return {};
  return {true, 1.0 - std::exp(-model.avoidance.tau_per_m * summary.min_distance_m)};
}

Vec2 CorrectedCentreForce(const NavigationModel& model, const CentreState& centre,
                          const TeamObstacleSummary& summary, const CentreCorrection& correction) {
  const Vec2 desired = DesiredCentreForce(model.centre_law, centre);
  if (!correction.active) return desired;
  // Eq. 7: f_cvdes + k_p (x_m - c)(1 - e^(-tau r_m)).
  return desired + model.avoidance.k_p * correction.weight * (summary.mean_position_m - centre.p_m);
}

}  // namespace

Vec2 CentreForce(const NavigationModel& model, const CentreState& centre,
                 const TeamObstacleSummary& summary) {
  return CorrectedCentreForce(model, centre, summary, MakeCentreCorrection(model, summary));
}

// ---------------------------------------------------------------------------
// Shared by both steppers: the RK4 state and the discrete phase updates
// ---------------------------------------------------------------------------

namespace {

/// The joint state integrated by RK4: own agent and own copy of the centre.
struct Joint {
  Vec2 p, v, c, cv;
};

struct JointRate {
  Vec2 dp, dv, dc, dcv;
};

Joint Add(const Joint& x, const JointRate& k, double h) {
  return {x.p + h * k.dp, x.v + h * k.dv, x.c + h * k.dc, x.cv + h * k.dcv};
}

/// Phase transitions of Eq. 5 (docs/model.md#eq-5-obstacle-avoidance),
/// evaluated at a substep boundary from the agent's own position.
void UpdateContacts(const NavigationModel& model, const CentreEscape& escape, int self_id,
                    std::span<const PeerState> team, AgentState& agent, const Vec2& c) {
  for (size_t j = 0; j < model.obstacles.size(); ++j) {
    const Obstacle& obstacle = model.obstacles[j];
    ObstacleContact& contact = agent.contacts[j];
    const double r = DistanceToBoundary(obstacle, agent.p_m).distance_m;
    if (contact.phase == ZonePhase::kInside) {
      if (r > obstacle.influence_m) contact.phase = ZonePhase::kLeft;
      continue;
    }
    if (r > obstacle.influence_m) continue;
    if (contact.phase == ZonePhase::kNeverInside) {
      // First entry: freeze the entry force and pick the rotation sense so the
      // field never opposes the motion: sigma = sign((p - c_obs) x f_entry).
      if (model.avoidance.entry_force == EntryForce::kFormation) {
        contact.entry_force_N =
            FormationForce(model.formation, model.agent.charge_C, self_id, agent.p_m, c, team);
        AddCentreEscape(escape, agent.p_m, c, contact.entry_force_N);
      } else {
        contact.entry_force_N =
            (model.agent.damping_Nspm + model.agent.extra_damping_Nspm) * agent.v_mps;
      }
      contact.sigma =
          Cross(agent.p_m - obstacle.centre_m, contact.entry_force_N) < 0.0 ? -1.0 : 1.0;
    }
    contact.phase = ZonePhase::kInside;  // re-entry keeps entry force and sigma
  }
}

/// The optional speed limit of the navigation agent
/// (docs/model.md#integrated-system-section-v); 0 = none, the paper.
void LimitSpeed(const AgentParams& agent_params, Vec2& v_mps) {
  const double max_speed = agent_params.max_speed_mps;
  if (!(max_speed > 0.0)) return;
  const double speed = v_mps.norm();
  if (speed > max_speed) v_mps *= max_speed / speed;
}

// ---------------------------------------------------------------------------
// The far-field option for one agent (an APPROXIMATION, off unless a
// scenario sets formation.far_field_m; docs/benchmarks.md). The same
// operations, in the same order, as one lane of repulsion.cpp's
// ExpandLanes / ApproximateSumLanes.
// ---------------------------------------------------------------------------

/// The peers farther than the radius from p0 (the agent's position at the
/// start of the sample), linearised about p0: F_far(p0) and J_far(p0).
struct FarFieldExpansion {
  Vec2 p0 = Vec2::Zero();
  double radius2 = 0.0;  ///< far_field_m^2
  double fx = 0.0, fy = 0.0;
  double jxx = 0.0, kxy = 0.0, jyy = 0.0;  ///< J_far = [[jxx, -kxy], [-kxy, jyy]]
};

FarFieldExpansion ExpandFarField(std::span<const PeerState> team, int self_id, const Vec2& p0,
                                 double far_field_m) {
  FarFieldExpansion e;
  e.p0 = p0;
  e.radius2 = far_field_m * far_field_m;
  for (const PeerState& peer : team) {
    const double dx = p0.x() - peer.p_m.x(), dy = p0.y() - peer.p_m.y();
    const double r2 = dx * dx + dy * dy;
    if (r2 <= 0.0 || peer.robot_id == self_id) continue;
    if (!(r2 > e.radius2)) continue;  // near: summed exactly at every stage
    const double inv = 1.0 / (r2 * std::sqrt(r2));
    const double k = 3.0 / r2;
    e.fx += dx * inv;
    e.fy += dy * inv;
    e.jxx += (1.0 - k * dx * dx) * inv;
    e.kxy += k * dx * dy * inv;
    e.jyy += (1.0 - k * dy * dy) * inv;
  }
  return e;
}

/// The approximate peer sum at p: the far peers' expansion plus the near
/// peers (chosen at p0) summed exactly.
Vec2 ApproximatePeerSum(const FarFieldExpansion& e, std::span<const PeerState> team, int self_id,
                        const Vec2& p) {
  const double ddx = p.x() - e.p0.x(), ddy = p.y() - e.p0.y();
  const double ax = e.fx + (e.jxx * ddx - e.kxy * ddy);
  const double ay = e.fy + (e.jyy * ddy - e.kxy * ddx);
  double nx = 0.0, ny = 0.0;
  for (const PeerState& peer : team) {
    const double d0x = e.p0.x() - peer.p_m.x(), d0y = e.p0.y() - peer.p_m.y();
    const double r0 = d0x * d0x + d0y * d0y;
    if (r0 <= 0.0 || peer.robot_id == self_id || r0 > e.radius2) continue;  // not a near peer
    const double dx = p.x() - peer.p_m.x(), dy = p.y() - peer.p_m.y();
    const double r2 = dx * dx + dy * dy;
    if (r2 <= 0.0) continue;
    const double s = r2 * std::sqrt(r2);
    nx += dx / s;
    ny += dy / s;
  }
  return {ax + nx, ay + ny};
}

}  // namespace

// ---------------------------------------------------------------------------
// The plain step: one agent, scalar, stage by stage as the paper writes it
// ---------------------------------------------------------------------------

void StepNavigation(const NavigationModel& model, int self_id, std::span<const PeerState> team,
                    AgentState& agent, CentreState& centre) {
  SafetyCounts ignored;
  StepNavigation(model, self_id, team, agent, centre, ignored);
}

void StepNavigation(const NavigationModel& model, int self_id, std::span<const PeerState> team,
                    AgentState& agent, CentreState& centre, SafetyCounts& safety) {
  const FormationParams& formation = model.formation;
  const double q = model.agent.charge_C;
  // Eq. 6: mean position x_m and closest approach r_m of the team, from the
  // exchange, which is held over the sample.
  const TeamObstacleSummary summary = SummariseTeam(model, team);
  // Centre-escape option (off unless the scenario asks for it).
  const CentreEscape escape = MakeCentreEscape(model, team.size());
  // Far-field option: the expansion about the position at the start of the
  // sample (unused when the option is off).
  const bool far_field = model.repulsion.far_field_m > 0.0;
  const FarFieldExpansion expansion =
      far_field ? ExpandFarField(team, self_id, agent.p_m, model.repulsion.far_field_m)
                : FarFieldExpansion{};

  // d/dt of (p, p', c, c') at the stage state y, with the obstacle phases
  // and the peers held.
  auto rate = [&](const Joint& y) -> JointRate {
    // Eq. 3: f^E = k_r q^2 sum_{i != k} (p_k - p_i) / |p_k - p_i|^3.
    const Vec2 f_e = far_field
                         ? formation.k_r * q * q * ApproximatePeerSum(expansion, team, self_id, y.p)
                         : RepulsionForce(formation, q, self_id, y.p, team);
    // Eq. 2: f^FC = f^E - k_sk (p - c)(|p - c|^2 - alpha^2).
    Vec2 f = f_e + AttractionForce(formation, y.p, y.c);
    // Optional remedy: pushed off the centre (docs/model.md#remedy-centre-escape).
    AddCentreEscape(escape, y.p, y.c, f);
    // Eq. 5: each obstacle whose zone the agent has entered bends f in turn.
    for (size_t j = 0; j < model.obstacles.size(); ++j) {
      const ObstacleContact& contact = agent.contacts[j];
      if (contact.phase == ZonePhase::kNeverInside) continue;
      const BoundaryDistance bd = DistanceToBoundary(model.obstacles[j], y.p);
      const double r = std::max(bd.distance_m, model.avoidance.min_distance_m);
      f = AvoidanceForce(model.avoidance, model.obstacles[j], contact, r, bd.normal, f);
    }
    // Eqs. 4 and 7: the planner's force on the centre, corrected towards x_m
    // while the team is near an obstacle.
    CentreState c = centre;
    c.p_m = y.c;
    c.v_mps = y.cv;
    const Vec2 f_cv = CentreForce(model, c, summary);
    // Eq. 1 for the agent and Eq. 4 for the centre: M p'' = f - (B + k_d) p'.
    Vec2 a = PointMassAcceleration(model.agent, f, y.v);
    // Optional safety layer (docs/safety.md): the nearest acceleration that
    // keeps the barriers of the held peers and the obstacles.
    if (model.safety.barrier) {
      const SafeInput safe = SafeAcceleration(model, self_id, y.p, y.v, team, a);
      safety.stages_modified += safe.status == SafetyStatus::kModified;
      safety.stages_infeasible += safe.status == SafetyStatus::kInfeasible;
      a = safe.u;
    }
    return {y.v, a, y.cv, PointMassAcceleration(model.agent, f_cv, y.cv)};
  };

  const double h = model.sample_time_s / model.substeps;
  for (int i = 0; i < model.substeps; ++i) {
    // Discrete updates at the substep boundary: obstacle phases (Eq. 5) and
    // the planner's waypoint.
    UpdateContacts(model, escape, self_id, team, agent, centre.p_m);
    AdvanceWaypoint(model.centre_law, centre);
    // Classical RK4 on (agent, centre).
    const Joint x{agent.p_m, agent.v_mps, centre.p_m, centre.v_mps};
    const JointRate k1 = rate(x);
    const JointRate k2 = rate(Add(x, k1, h / 2));
    const JointRate k3 = rate(Add(x, k2, h / 2));
    const JointRate k4 = rate(Add(x, k3, h));
    agent.p_m = x.p + h / 6 * (k1.dp + 2 * k2.dp + 2 * k3.dp + k4.dp);
    agent.v_mps = x.v + h / 6 * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
    centre.p_m = x.c + h / 6 * (k1.dc + 2 * k2.dc + 2 * k3.dc + k4.dc);
    centre.v_mps = x.cv + h / 6 * (k1.dcv + 2 * k2.dcv + 2 * k3.dcv + k4.dcv);
    LimitSpeed(model.agent, agent.v_mps);
  }
}

// ---------------------------------------------------------------------------
// The fast team step: the plain step's arithmetic for every agent, with the
// team summary computed once and the peer sums of groups of agents in SIMD
// lanes (one agent per lane), so each agent's bits are unchanged.
// ---------------------------------------------------------------------------

struct NavigationScratch::Buffers {
  repulsion::TeamColumns columns;             ///< the exchange in columns
  std::vector<repulsion::NearList> job_near;  ///< far-field option: near peers, one per job
};

NavigationScratch::NavigationScratch() : buffers_(std::make_unique<Buffers>()) {}
NavigationScratch::~NavigationScratch() = default;
NavigationScratch::NavigationScratch(const NavigationScratch&)
    : buffers_(std::make_unique<Buffers>()) {}
NavigationScratch& NavigationScratch::operator=(const NavigationScratch&) {
  return *this;  // the contents are never state: keep our own buffers
}
NavigationScratch::NavigationScratch(NavigationScratch&&) noexcept = default;
NavigationScratch& NavigationScratch::operator=(NavigationScratch&&) noexcept = default;

NavigationScratch::Buffers& NavigationScratch::buffers() {
  if (!buffers_) buffers_ = std::make_unique<Buffers>();  // moved from
  return *buffers_;
}

namespace {

/// Net force on the agent: f^FC (from the peer sum) passed through each
/// obstacle's law in turn (as in StepNavigation).
Vec2 AgentForce(const NavigationModel& model, const CentreEscape& escape, const AgentState& agent,
                const Vec2& p, const Vec2& c, const Vec2& repulsion_sum) {
  Vec2 f = FormationForceFromSum(model.formation, model.agent.charge_C, p, c, repulsion_sum);
  AddCentreEscape(escape, p, c, f);
  for (size_t j = 0; j < model.obstacles.size(); ++j) {
    const ObstacleContact& contact = agent.contacts[j];
    if (contact.phase == ZonePhase::kNeverInside) continue;
    const BoundaryDistance bd = DistanceToBoundary(model.obstacles[j], p);
    const double r = std::max(bd.distance_m, model.avoidance.min_distance_m);
    f = AvoidanceForce(model.avoidance, model.obstacles[j], contact, r, bd.normal, f);
  }
  return f;
}

JointRate Rate(const NavigationModel& model, const TeamObstacleSummary& summary,
               const CentreCorrection& correction, const CentreEscape& escape,
               const AgentState& agent, const CentreState& centre_held, const Joint& x,
               const Vec2& repulsion_sum) {
  CentreState centre = centre_held;
  centre.p_m = x.c;
  centre.v_mps = x.cv;
  const Vec2 f_agent = AgentForce(model, escape, agent, x.p, x.c, repulsion_sum);
  const Vec2 f_centre = CorrectedCentreForce(model, centre, summary, correction);
  return {x.v, PointMassAcceleration(model.agent, f_agent, x.v), x.cv,
          PointMassAcceleration(model.agent, f_centre, x.cv)};
}

/// One agent advanced by StepLanes.
struct Lane {
  int self_id = 0;
  AgentState* agent = nullptr;
  CentreState* centre = nullptr;
  Joint x{};         ///< state at the start of the substep
  Joint y{};         ///< state at the current stage
  JointRate k[4]{};  ///< RK4 rates
};

/// StepNavigation's substeps for `count` agents at once. `sums(lanes, count,
/// out)` writes the peer sum at lanes[l].y.p to out[l].
template <typename Sums>
void StepLanes(const NavigationModel& model, std::span<const PeerState> team,
               const TeamObstacleSummary& summary, const CentreCorrection& correction,
               const CentreEscape& escape, Lane* lanes, int count, Sums&& sums) {
  const double h = model.sample_time_s / model.substeps;
  Vec2 repulsion_sum[repulsion::kLanes];
  for (int i = 0; i < model.substeps; ++i) {
    for (int l = 0; l < count; ++l) {
      Lane& a = lanes[l];
      UpdateContacts(model, escape, a.self_id, team, *a.agent, a.centre->p_m);
      AdvanceWaypoint(model.centre_law, *a.centre);
      a.x = {a.agent->p_m, a.agent->v_mps, a.centre->p_m, a.centre->v_mps};
    }
    for (int stage = 0; stage < 4; ++stage) {
      for (int l = 0; l < count; ++l) {
        Lane& a = lanes[l];
        a.y = stage == 0 ? a.x : Add(a.x, a.k[stage - 1], stage == 3 ? h : h / 2);
      }
      sums(lanes, count, repulsion_sum);
      for (int l = 0; l < count; ++l) {
        Lane& a = lanes[l];
        a.k[stage] =
            Rate(model, summary, correction, escape, *a.agent, *a.centre, a.y, repulsion_sum[l]);
      }
    }
    for (int l = 0; l < count; ++l) {
      Lane& a = lanes[l];
      const JointRate &k1 = a.k[0], &k2 = a.k[1], &k3 = a.k[2], &k4 = a.k[3];
      const Joint& x = a.x;
      AgentState& agent = *a.agent;
      CentreState& centre = *a.centre;
      agent.p_m = x.p + h / 6 * (k1.dp + 2 * k2.dp + 2 * k3.dp + k4.dp);
      agent.v_mps = x.v + h / 6 * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
      centre.p_m = x.c + h / 6 * (k1.dc + 2 * k2.dc + 2 * k3.dc + k4.dc);
      centre.v_mps = x.cv + h / 6 * (k1.dcv + 2 * k2.dcv + 2 * k3.dcv + k4.dcv);
      LimitSpeed(model.agent, agent.v_mps);
    }
  }
}

/// One group of at most kLanes agents, exact or with the far-field option.
void StepGroup(const NavigationModel& model, std::span<const PeerState> team,
               const TeamObstacleSummary& summary, const CentreCorrection& correction,
               const CentreEscape& escape, const repulsion::TeamColumns& columns,
               repulsion::NearList& near, Lane* lanes, int count) {
  constexpr int kLanes = repulsion::kLanes;
  const InstructionSet isa = model.repulsion.instruction_set;
  double self_id[kLanes];
  for (int l = 0; l < kLanes; ++l) {
    // Unused lanes repeat the last agent; their results are dropped.
    self_id[l] = static_cast<double>(lanes[std::min(l, count - 1)].self_id);
  }
  auto positions = [&](const Lane* ls, double* px, double* py) {
    for (int l = 0; l < kLanes; ++l) {
      const Vec2& p = ls[std::min(l, count - 1)].y.p;
      px[l] = p.x();
      py[l] = p.y();
    }
  };
  const double far = model.repulsion.far_field_m;
  if (far > 0.0 && near.index.capacity() < team.size()) {
    // At most every peer is near: grow once, never during later samples.
    near.index.reserve(team.size());
    near.lanes.reserve(team.size());
  }
  if (!(far > 0.0)) {
    StepLanes(model, team, summary, correction, escape, lanes, count,
              [&](const Lane* ls, int n, Vec2* out) {
                alignas(64) double px[kLanes], py[kLanes], sx[kLanes], sy[kLanes];
                positions(ls, px, py);
                repulsion::SumLanes(isa, columns, px, py, self_id, sx, sy);
                for (int l = 0; l < n; ++l) out[l] = Vec2(sx[l], sy[l]);
              });
    return;
  }
  // Far-field option: expansion about the agents' positions at the start of
  // the sample.
  repulsion::FarField expansion;
  {
    alignas(64) double p0x[kLanes], p0y[kLanes];
    for (int l = 0; l < kLanes; ++l) {
      const Vec2& p = lanes[std::min(l, count - 1)].agent->p_m;
      p0x[l] = p.x();
      p0y[l] = p.y();
    }
    repulsion::ExpandLanes(isa, columns, p0x, p0y, self_id, far * far, expansion, near);
  }
  StepLanes(model, team, summary, correction, escape, lanes, count,
            [&](const Lane* ls, int n, Vec2* out) {
              alignas(64) double px[kLanes], py[kLanes], sx[kLanes], sy[kLanes];
              positions(ls, px, py);
              repulsion::ApproximateSumLanes(isa, columns, expansion, near, px, py, sx, sy);
              for (int l = 0; l < n; ++l) out[l] = Vec2(sx[l], sy[l]);
            });
}

}  // namespace

void StepNavigationTeam(const NavigationModel& model, std::span<const PeerState> team,
                        std::span<const AgentSlot> agents, NavigationScratch& scratch,
                        ParallelJobs* parallel) {
  if (agents.empty()) return;
  if (model.safety.barrier) {
    // The lanes do not carry the safety layer (docs/safety.md): with it on,
    // every agent takes the plain step, which is the definition anyway.
    for (const AgentSlot& slot : agents) {
      StepNavigation(model, slot.robot_id, team, *slot.agent, *slot.centre);
    }
    return;
  }
  NavigationScratch::Buffers& buffers = scratch.buffers();
  const TeamObstacleSummary summary = SummariseTeam(model, team);
  const CentreCorrection correction = MakeCentreCorrection(model, summary);
  const CentreEscape escape = MakeCentreEscape(model, team.size());
  buffers.columns.Assign(team);
  constexpr int kLanes = repulsion::kLanes;
  const int groups = static_cast<int>((agents.size() + kLanes - 1) / kLanes);
  // Groups are independent given the exchange: each job takes a contiguous
  // range of them with its own near list, so any split gives the same bits.
  const int jobs = parallel && static_cast<int>(agents.size()) >= parallel->min_agents
                       ? std::min(parallel->Concurrency(), groups)
                       : 1;
  if (buffers.job_near.size() < static_cast<size_t>(jobs)) buffers.job_near.resize(jobs);
  auto run_job = [&](int job) {
    const int first_group = groups * job / jobs, end_group = groups * (job + 1) / jobs;
    for (int g = first_group; g < end_group; ++g) {
      const size_t first = static_cast<size_t>(g) * kLanes;
      const int count = static_cast<int>(std::min<size_t>(kLanes, agents.size() - first));
      Lane lanes[kLanes];
      for (int l = 0; l < count; ++l) {
        const AgentSlot& slot = agents[first + static_cast<size_t>(l)];
        lanes[l].self_id = slot.robot_id;
        lanes[l].agent = slot.agent;
        lanes[l].centre = slot.centre;
      }
      StepGroup(model, team, summary, correction, escape, buffers.columns,
                buffers.job_near[static_cast<size_t>(job)], lanes, count);
    }
  };
  if (jobs == 1) {
    run_job(0);
    return;
  }
  parallel->Run(
      jobs, [](void* context, int job) { (*static_cast<decltype(run_job)*>(context))(job); },
      &run_job);
}

AgentState MakeAgentState(const Vec2& p_m, const Vec2& v_mps) {
  AgentState s;
  s.p_m = p_m;
  s.v_mps = v_mps;
  return s;
}

double EquilibriumRadius(const FormationParams& formation, double charge_C, int n_agents) {
  return RingEquilibriumRadius(formation, charge_C, n_agents, 0);
}

double RingEquilibriumRadius(const FormationParams& formation, double charge_C, int ring_size,
                             int centre_agents) {
  // Radial balance on one agent of a regular M-ring of radius r: the ring's
  // other agents at chords 2 r sin(pi j / M) push it outwards with
  // k_r q^2 / (4 r^2) sum_j csc(pi j / M), an agent at the centre with
  // k_r q^2 / r^2; the attraction of Eq. 2 pulls it in with k_sk r (r^2 - alpha^2).
  const double a = formation.alpha_m;
  double csc_sum = 0.0;
  for (int j = 1; j < ring_size; ++j) csc_sum += 1.0 / std::sin(std::numbers::pi * j / ring_size);
  const double push = formation.k_r * charge_C * charge_C * (csc_sum / 4.0 + centre_agents);
  if (ring_size < 1 || push <= 0.0 || formation.k_sk <= 0.0) return a;
  // g(r) = k_sk r^3 (r^2 - alpha^2) - push: negative at alpha, increasing above it.
  auto g = [&](double r) { return formation.k_sk * r * r * r * (r * r - a * a) - push; };
  double lo = a, hi = std::max(2.0 * a, 1.0);
  while (g(hi) < 0.0) hi *= 2.0;
  for (int it = 0; it < 200 && hi - lo > 1e-14 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double ExchangeCouplingStiffness(const FormationParams& formation, double charge_C, int n_agents) {
  if (n_agents < 2) return 0.0;
  const double r = EquilibriumRadius(formation, charge_C, n_agents);
  double sum = 0.0;
  for (int j = 1; j < n_agents; ++j) {
    const double d = 2.0 * r * std::sin(std::numbers::pi * j / n_agents);
    sum += 2.0 / (d * d * d);
  }
  return formation.k_r * charge_C * charge_C * sum;
}

double HeldExchangeNumber(const NavigationModel& model, int n_agents) {
  const double damping = model.agent.damping_Nspm + model.agent.extra_damping_Nspm;
  return ExchangeCouplingStiffness(model.formation, model.agent.charge_C, n_agents) *
         model.sample_time_s / damping;
}

}  // namespace formation
