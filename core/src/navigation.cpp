#include "formation/navigation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace formation {

// ---------------------------------------------------------------------------
// Formation control (Eqs. 2-3)
// ---------------------------------------------------------------------------

Vec2 RepulsionForce(const FormationParams& formation, double charge_C, int self_id, const Vec2& p_m,
                    std::span<const PeerState> team) {
  // Eq. 3, with q_ki read as q_i: k_r q_k q_i (p_k - p_i) / |p_k - p_i|^3.
  Vec2 sum = Vec2::Zero();
  for (const PeerState& peer : team) {
    if (peer.robot_id == self_id) continue;
    const Vec2 d = p_m - peer.p_m;
    const double r2 = d.squaredNorm();
    if (r2 <= 0.0) continue;  // coincident agents: no defined direction
    sum += d / (r2 * std::sqrt(r2));
  }
  return formation.k_r * charge_C * charge_C * sum;
}

Vec2 AttractionForce(const FormationParams& formation, const Vec2& p_m, const Vec2& c_m) {
  // Eq. 2: -k_sk (p - c)(|p - c|^2 - alpha^2).
  const Vec2 d = p_m - c_m;
  return -formation.k_sk * (d.squaredNorm() - formation.alpha_m * formation.alpha_m) * d;
}

Vec2 FormationForce(const FormationParams& formation, double charge_C, int self_id, const Vec2& p_m,
                    const Vec2& c_m, std::span<const PeerState> team) {
  return RepulsionForce(formation, charge_C, self_id, p_m, team) +
         AttractionForce(formation, p_m, c_m);
}

// ---------------------------------------------------------------------------
// Obstacle avoidance (Eq. 5, three-phase reading of model notes 2)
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

Vec2 CentreForce(const NavigationModel& model, const CentreState& centre,
                 const TeamObstacleSummary& summary) {
  const Vec2 desired = DesiredCentreForce(model.centre_law, centre);
  if (!(summary.min_distance_m <= summary.influence_m)) return desired;
  // Eq. 7: f_cvdes + k_p (x_m - c)(1 - e^(-tau r_m)).
  const double w = 1.0 - std::exp(-model.avoidance.tau_per_m * summary.min_distance_m);
  return desired + model.avoidance.k_p * w * (summary.mean_position_m - centre.p_m);
}

// ---------------------------------------------------------------------------
// Step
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

/// Net force on the agent: f^FC passed through each obstacle's law in turn.
Vec2 AgentForce(const NavigationModel& model, int self_id, std::span<const PeerState> team,
                const AgentState& agent, const Vec2& p, const Vec2& c) {
  Vec2 f = FormationForce(model.formation, model.agent.charge_C, self_id, p, c, team);
  for (size_t j = 0; j < model.obstacles.size(); ++j) {
    const ObstacleContact& contact = agent.contacts[j];
    if (contact.phase == ZonePhase::kNeverInside) continue;
    const BoundaryDistance bd = DistanceToBoundary(model.obstacles[j], p);
    const double r = std::max(bd.distance_m, model.avoidance.min_distance_m);
    f = AvoidanceForce(model.avoidance, model.obstacles[j], contact, r, bd.normal, f);
  }
  return f;
}

JointRate Rate(const NavigationModel& model, int self_id, std::span<const PeerState> team,
               const TeamObstacleSummary& summary, const AgentState& agent,
               const CentreState& centre_held, const Joint& x) {
  CentreState centre = centre_held;
  centre.p_m = x.c;
  centre.v_mps = x.cv;
  const Vec2 f_agent = AgentForce(model, self_id, team, agent, x.p, x.c);
  const Vec2 f_centre = CentreForce(model, centre, summary);
  return {x.v, PointMassAcceleration(model.agent, f_agent, x.v), x.cv,
          PointMassAcceleration(model.agent, f_centre, x.cv)};
}

/// Phase transitions of model notes 2, evaluated at a substep boundary.
void UpdateContacts(const NavigationModel& model, int self_id, std::span<const PeerState> team,
                    AgentState& agent, const Vec2& c) {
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
      contact.entry_force_N =
          model.avoidance.entry_force == EntryForce::kFormation
              ? FormationForce(model.formation, model.agent.charge_C, self_id, agent.p_m, c, team)
              : Vec2((model.agent.damping_Nspm + model.agent.extra_damping_Nspm) * agent.v_mps);
      contact.sigma = Cross(agent.p_m - obstacle.centre_m, contact.entry_force_N) < 0.0 ? -1.0 : 1.0;
    }
    contact.phase = ZonePhase::kInside;  // re-entry keeps entry force and sigma
  }
}

}  // namespace

void StepNavigation(const NavigationModel& model, int self_id, std::span<const PeerState> team,
                    AgentState& agent, CentreState& centre) {
  const TeamObstacleSummary summary = SummariseTeam(model, team);
  const double h = model.sample_time_s / model.substeps;
  for (int i = 0; i < model.substeps; ++i) {
    // Stage 1: discrete updates at the substep boundary.
    UpdateContacts(model, self_id, team, agent, centre.p_m);
    AdvanceWaypoint(model.centre_law, centre);

    // Stage 2: classical RK4 on (agent, centre) with the peers held.
    const Joint x{agent.p_m, agent.v_mps, centre.p_m, centre.v_mps};
    const JointRate k1 = Rate(model, self_id, team, summary, agent, centre, x);
    const JointRate k2 = Rate(model, self_id, team, summary, agent, centre, Add(x, k1, h / 2));
    const JointRate k3 = Rate(model, self_id, team, summary, agent, centre, Add(x, k2, h / 2));
    const JointRate k4 = Rate(model, self_id, team, summary, agent, centre, Add(x, k3, h));
    agent.p_m = x.p + h / 6 * (k1.dp + 2 * k2.dp + 2 * k3.dp + k4.dp);
    agent.v_mps = x.v + h / 6 * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
    centre.p_m = x.c + h / 6 * (k1.dc + 2 * k2.dc + 2 * k3.dc + k4.dc);
    centre.v_mps = x.cv + h / 6 * (k1.dcv + 2 * k2.dcv + 2 * k3.dcv + k4.dcv);

    // Stage 3: optional speed limit of the navigation agent (model notes 5).
    const double max_speed = model.agent.max_speed_mps;
    if (max_speed > 0.0) {
      const double speed = agent.v_mps.norm();
      if (speed > max_speed) agent.v_mps *= max_speed / speed;
    }
  }
}

AgentState MakeAgentState(const Vec2& p_m, const Vec2& v_mps) {
  AgentState s;
  s.p_m = p_m;
  s.v_mps = v_mps;
  return s;
}

double EquilibriumRadius(const FormationParams& formation, double charge_C, int n_agents) {
  if (n_agents < 2) return formation.alpha_m;
  double csc_sum = 0.0;
  for (int j = 1; j < n_agents; ++j) csc_sum += 1.0 / std::sin(std::numbers::pi * j / n_agents);
  const double rhs = formation.k_r * charge_C * charge_C * csc_sum / 4.0;
  // g(r) = k_sk r^3 (r^2 - alpha^2) - rhs is increasing for r > alpha: bisect.
  const double a = formation.alpha_m;
  auto g = [&](double r) { return formation.k_sk * r * r * r * (r * r - a * a) - rhs; };
  double lo = a, hi = std::max(2.0 * a, 1.0);
  while (g(hi) < 0.0) hi *= 2.0;
  for (int it = 0; it < 200 && hi - lo > 1e-14 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace formation
