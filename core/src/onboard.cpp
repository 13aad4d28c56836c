#include "formation/onboard.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace formation {

Reference UnicycleReferenceAt(const UnicycleReferenceSpec& spec, double t_s) {
  const bool moving = t_s < spec.stop_time_s;
  const double t = std::min(t_s, spec.stop_time_s);
  RobotState pose = AdvancePoseExact(spec.start, spec.v_mps, spec.omega_radps, t);
  pose.v_mps = moving ? spec.v_mps : 0.0;
  pose.omega_radps = moving ? spec.omega_radps : 0.0;
  return UnicycleReference(pose, 0.0, 0.0);
}

ScheduleSteps ToSteps(const IntegratedSchedule& schedule, double dt) {
  auto n = [dt](double s) { return static_cast<long long>(std::llround(s / dt)); };
  return {n(schedule.hold_s), n(schedule.batch_s), n(schedule.generation_s),
          n(schedule.waypoint_period_s)};
}

SchedulePosition LocateStep(const ScheduleSteps& steps, long long step) {
  SchedulePosition pos;
  if (step < steps.hold) return pos;
  pos.batch = (step - steps.hold) / steps.batch;
  pos.j = (step - steps.hold) % steps.batch;
  pos.phase = pos.j == 0                  ? OnboardPhase::kReset
              : pos.j <= steps.generation ? OnboardPhase::kGenerate
                                          : OnboardPhase::kCatchUp;
  return pos;
}

OnboardState MakeOnboardState(const RobotState& pose, const CentreState& centre) {
  OnboardState s;
  s.agent = MakeAgentState(Vec2(pose.x_m, pose.y_m));
  s.centre = centre;
  s.heading_hold_rad = pose.theta_rad;
  s.reference = StationaryReference(pose.x_m, pose.y_m, pose.theta_rad);
  return s;
}

namespace {
/// Below this reference speed the heading is held, not taken from the path [m/s].
constexpr double kMinHeadingSpeed_mps = 0.05;

/// The reference's turn rate c / n (and its derivative) from the path's
/// cross term c = x' y'' - y' x'' and n = |p'|^2, with their derivatives dc,
/// dn; clamped at the robot's limit, where the derivative is dropped.
void SetTurnRate(double c, double dc, double n, double dn, double max_turn_rate_radps,
                 Reference& ref) {
  const double rate = c / n;
  if (std::abs(rate) > max_turn_rate_radps) {
    ref.thetad_radps = std::copysign(max_turn_rate_radps, rate);
    ref.thetadd_radps2 = 0.0;
  } else {
    ref.thetad_radps = rate;
    ref.thetadd_radps2 = (dc * n - c * dn) / (n * n);
  }
}

/// A point of the cubic Hermite from (p0, m0) to (p1, m1) over a segment of
/// T seconds, at u in [0, 1] (tangents m in units of the segment): the
/// position and its first three time derivatives, by the chain rule.
struct PathPoint {
  Vec2 p, dp, ddp, dddp;
};
PathPoint CubicHermite(const Vec2& p0, const Vec2& m0, const Vec2& p1, const Vec2& m1, double T,
                       double u) {
  const double u2 = u * u, u3 = u2 * u;
  return {(2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * p1 +
              (u3 - u2) * m1,
          ((6 * u2 - 6 * u) * p0 + (3 * u2 - 4 * u + 1) * m0 + (-6 * u2 + 6 * u) * p1 +
           (3 * u2 - 2 * u) * m1) /
              T,
          ((12 * u - 6) * p0 + (6 * u - 4) * m0 + (-12 * u + 6) * p1 + (6 * u - 2) * m1) / (T * T),
          (12 * p0 + 6 * m0 - 12 * p1 + 6 * m1) / (T * T * T)};
}
}  // namespace

Reference WaypointReference(const OnboardState& state, double period_s, double tau_s,
                            double fallback_heading_rad, double max_turn_rate_radps) {
  const int last = state.waypoint_count - 1;
  const double u_total = std::max(tau_s, 0.0) / period_s;
  const int i = std::min(static_cast<int>(u_total), std::max(last - 1, 0));
  Reference ref;
  if (last < 1) {
    ref = StationaryReference(state.waypoints[0].p_m.x(), state.waypoints[0].p_m.y(),
                              fallback_heading_rad);
    return ref;
  }
  // Cubic Hermite on [w_i, w_{i+1}] in u in [0, 1]; derivatives by the chain rule.
  const double u = std::clamp(u_total - i, 0.0, 1.0);
  const double T = period_s;
  const auto [p, dp, ddp, dddp] =
      CubicHermite(state.waypoints[i].p_m, T * state.waypoints[i].v_mps, state.waypoints[i + 1].p_m,
                   T * state.waypoints[i + 1].v_mps, T, u);
  ref.x_m = p.x();
  ref.y_m = p.y();
  ref.xd_mps = dp.x();
  ref.yd_mps = dp.y();
  ref.xdd_mps2 = ddp.x();
  ref.ydd_mps2 = ddp.y();
  // Heading along the velocity: theta = atan2(y', x'), theta' = (x'y'' - y'x'')/|v|^2,
  // theta'' from the quotient rule with the jerk. Below a crawl the heading
  // is not defined by the path (its derivatives grow like 1/|v|^2 and
  // 1/|v|^4): hold the previous heading with zero rates.
  const double n = dp.squaredNorm();
  if (n < kMinHeadingSpeed_mps * kMinHeadingSpeed_mps) {
    ref.theta_rad = fallback_heading_rad;
  } else {
    const double c = Cross(dp, ddp);
    const double dc = Cross(dp, dddp);
    const double dn = 2.0 * dp.dot(ddp);
    // Keep theta continuous with the fallback (no jump by 2 pi).
    ref.theta_rad =
        fallback_heading_rad + WrapToPi(std::atan2(dp.y(), dp.x()) - fallback_heading_rad);
    // The robot cannot turn faster than its limit, so neither does the
    // reference: where the path's turn rate exceeds it (a crawl through a
    // bend), the rate is clamped and its derivative dropped.
    SetTurnRate(c, dc, n, dn, max_turn_rate_radps, ref);
  }
  ref.stationary = false;
  return ref;
}

double ContinuousTimeScale(const IntegratedSchedule& schedule) {
  return schedule.batch_s / schedule.generation_s;
}

namespace {

// The reference along a path point with its first three time derivatives:
// heading along the velocity (or its opposite, see below).
Reference PathReference(const Vec2& p, const Vec2& dp, const Vec2& ddp, const Vec2& dddp,
                        double fallback_heading_rad, double max_turn_rate_radps);

// The reference on a cubic Hermite segment (CubicHermite).
Reference HermiteSegment(const Vec2& p0, const Vec2& m0, const Vec2& p1, const Vec2& m1, double T,
                         double u, double fallback_heading_rad, double max_turn_rate_radps) {
  const auto [p, dp, ddp, dddp] = CubicHermite(p0, m0, p1, m1, T, u);
  return PathReference(p, dp, ddp, dddp, fallback_heading_rad, max_turn_rate_radps);
}

// Quintic Hermite from (p0, m0, a0) to (p1, m1, a1) over T seconds at u in
// [0, 1] (m in units of the segment, a in units of the segment squared):
// position, velocity and acceleration continuous at the knots, hence the
// path's turn rate too.
Reference QuinticSegment(const Vec2& p0, const Vec2& m0, const Vec2& a0, const Vec2& p1,
                         const Vec2& m1, const Vec2& a1, double T, double u,
                         double fallback_heading_rad, double max_turn_rate_radps) {
  const double u2 = u * u, u3 = u2 * u, u4 = u3 * u, u5 = u4 * u;
  // Basis functions and their first three derivatives in u.
  const double h[6] = {1 - 10 * u3 + 15 * u4 - 6 * u5,    u - 6 * u3 + 8 * u4 - 3 * u5,
                       0.5 * (u2 - 3 * u3 + 3 * u4 - u5), 0.5 * (u3 - 2 * u4 + u5),
                       -4 * u3 + 7 * u4 - 3 * u5,         10 * u3 - 15 * u4 + 6 * u5};
  const double h1[6] = {-30 * u2 + 60 * u3 - 30 * u4,
                        1 - 18 * u2 + 32 * u3 - 15 * u4,
                        0.5 * (2 * u - 9 * u2 + 12 * u3 - 5 * u4),
                        0.5 * (3 * u2 - 8 * u3 + 5 * u4),
                        -12 * u2 + 28 * u3 - 15 * u4,
                        30 * u2 - 60 * u3 + 30 * u4};
  const double h2[6] = {-60 * u + 180 * u2 - 120 * u3,
                        -36 * u + 96 * u2 - 60 * u3,
                        0.5 * (2 - 18 * u + 36 * u2 - 20 * u3),
                        0.5 * (6 * u - 24 * u2 + 20 * u3),
                        -24 * u + 84 * u2 - 60 * u3,
                        60 * u - 180 * u2 + 120 * u3};
  const double h3[6] = {-60 + 360 * u - 360 * u2,       -36 + 192 * u - 180 * u2,
                        0.5 * (-18 + 72 * u - 60 * u2), 0.5 * (6 - 48 * u + 60 * u2),
                        -24 + 168 * u - 180 * u2,       60 - 360 * u + 360 * u2};
  const Vec2* c[6] = {&p0, &m0, &a0, &a1, &m1, &p1};
  Vec2 p = Vec2::Zero(), dp = Vec2::Zero(), ddp = Vec2::Zero(), dddp = Vec2::Zero();
  for (int k = 0; k < 6; ++k) {
    p += h[k] * *c[k];
    dp += h1[k] * *c[k];
    ddp += h2[k] * *c[k];
    dddp += h3[k] * *c[k];
  }
  return PathReference(p, dp / T, ddp / (T * T), dddp / (T * T * T), fallback_heading_rad,
                       max_turn_rate_radps);
}

Reference PathReference(const Vec2& p, const Vec2& dp, const Vec2& ddp, const Vec2& dddp,
                        double fallback_heading_rad, double max_turn_rate_radps) {
  Reference ref;
  ref.x_m = p.x();
  ref.y_m = p.y();
  ref.xd_mps = dp.x();
  ref.yd_mps = dp.y();
  ref.xdd_mps2 = ddp.x();
  ref.ydd_mps2 = ddp.y();
  ref.theta_rad = fallback_heading_rad;
  const double n = dp.squaredNorm();
  if (n >= kMinHeadingSpeed_mps * kMinHeadingSpeed_mps) {
    const double c = Cross(dp, ddp);
    const double dc = Cross(dp, dddp);
    const double dn = 2.0 * dp.dot(ddp);
    // The heading is the direction of travel or its opposite, whichever is
    // nearer the previous heading: where the path doubles back (its speed
    // passes through zero) the reference drives backwards instead of
    // turning on the spot (TravelHeading then points along the path). The
    // rates (x'y'' - y'x'')/|v|^2 are the same for both.
    double delta = WrapToPi(std::atan2(dp.y(), dp.x()) - fallback_heading_rad);
    if (std::abs(delta) > 0.5 * std::numbers::pi) {
      delta = WrapToPi(delta + std::numbers::pi);
    }
    ref.theta_rad = fallback_heading_rad + delta;
    SetTurnRate(c, dc, n, dn, max_turn_rate_radps, ref);
  }
  ref.stationary = false;
  return ref;
}

}  // namespace

Reference ContinuousBatchReference(const OnboardState& state, const IntegratedSchedule& schedule,
                                   double sample_time_s, double tau_s, double max_turn_rate_radps) {
  return ContinuousBatchReference(state, schedule, sample_time_s, tau_s, max_turn_rate_radps,
                                  state.reference.theta_rad);
}

Reference ContinuousBatchReference(const OnboardState& state, const IntegratedSchedule& schedule,
                                   double sample_time_s, double tau_s, double max_turn_rate_radps,
                                   double previous_heading_rad) {
  const double d = schedule.waypoint_period_s;
  const RobotState& j = state.join_pose;
  // Piece 1: the robot's motion at the reset, extrapolated with constant
  // (v, omega), until waypoint 1 exists (and as long as it does not).
  const int last = state.waypoint_count - 1;
  if (tau_s < d || last < 1) {
    RobotState pose = AdvancePoseExact(j, j.v_mps, j.omega_radps, std::min(tau_s, d));
    pose.v_mps = j.v_mps;
    pose.omega_radps = j.omega_radps;
    Reference ref = UnicycleReference(pose, 0.0, 0.0);
    ref.stationary = false;
    return ref;
  }
  // Piece 2: Hermite through the waypoints on the stretched time base,
  // waypoint i at i T (T = S d): segment 0 runs from the extrapolated state
  // at d to waypoint 1 at T, segment i >= 1 from waypoint i to i + 1.
  const ScheduleSteps steps = ToSteps(schedule, sample_time_s);
  const int n_total = static_cast<int>(std::max<long long>(steps.generation / steps.waypoint, 1));
  const double T = schedule.batch_s / n_total;
  int i = std::min(static_cast<int>(tau_s / T), n_total - 1);
  const double start = i == 0 ? d : i * T;
  const double length = i == 0 ? T - d : T;
  double u = std::clamp((tau_s - start) / length, 0.0, 1.0);
  if (i + 1 > last) {  // not generated yet (not with a valid schedule): wait at the last one
    i = last - 1;
    u = 1.0;
  }
  // Tangents in units of the segment: length times the velocity on the
  // stretched time base (the agents' velocity divided by S = T / d).
  const double to_real = length / T;  // (length / T) * d v_nav = length * v_nav / S
  Vec2 p0, m0;
  if (i == 0) {
    const RobotState at_d = AdvancePoseExact(j, j.v_mps, j.omega_radps, d);
    p0 = Vec2(at_d.x_m, at_d.y_m);
    m0 = length * j.v_mps * Vec2(std::cos(at_d.theta_rad), std::sin(at_d.theta_rad));
  } else {
    p0 = state.waypoints[i].p_m;
    m0 = to_real * d * state.waypoints[i].v_mps;
  }
  const Vec2 p1 = state.waypoints[i + 1].p_m;
  const Vec2 m1 = to_real * d * state.waypoints[i + 1].v_mps;
  if (schedule.curve == ReferenceCurve::kCubic) {
    return HermiteSegment(p0, m0, p1, m1, length, u, previous_heading_rad, max_turn_rate_radps);
  }
  // Quintic: the acceleration at each knot as well. Segment 0 starts with
  // the extrapolated motion's (centripetal v omega); waypoint k's is the
  // central difference of the waypoint velocities, on the stretched time
  // base (divided by S^2), in units of the segment squared. Waypoint k + 1
  // exists whenever knot k is in use for 2 <= k < n_total (segment k - 1
  // starts at (k - 1) T = 3 (k - 1) d >= (k + 1) d); waypoint 1 (used from
  // tau = d, when waypoint 2 does not exist yet) and the last one take the
  // backward difference, so no knot changes while it is in use.
  const double S = T / d;
  auto knot_acceleration = [&](int k) -> Vec2 {
    const int hi = std::min(k == 1 || k == n_total ? k : k + 1, last), lo = k - 1;
    const Vec2 a_nav = (state.waypoints[hi].v_mps - state.waypoints[lo].v_mps) /
                       (static_cast<double>(hi - lo) * d);
    return length * length * a_nav / (S * S);
  };
  Vec2 a0;
  if (i == 0) {
    const RobotState at_d = AdvancePoseExact(j, j.v_mps, j.omega_radps, d);
    a0 = length * length * j.v_mps * j.omega_radps *
         Vec2(-std::sin(at_d.theta_rad), std::cos(at_d.theta_rad));
  } else {
    a0 = knot_acceleration(i);
  }
  const Vec2 a1 = knot_acceleration(i + 1);
  return QuinticSegment(p0, m0, a0, p1, m1, a1, length, u, previous_heading_rad,
                        max_turn_rate_radps);
}

RobotParams GovernorRobot(const RobotParams& robot, double fraction) {
  RobotParams g = robot;
  g.actuator.max_torque_Nm *= fraction;
  g.actuator.stall_torque_Nm *= fraction;
  return g;
}

Reference GovernedReference(const TrackingParams& tracking, const RobotParams& governor_robot,
                            const Reference& curve, double sample_time_s, OnboardState& state) {
  // The virtual robot tracks the curve with the robot's own law and its
  // smaller torque range; what it does is feasible for the robot by
  // construction, with the rest of the range in reserve.
  const TrackingOutput g =
      ComputeTracking(tracking, governor_robot, state.governor, curve, state.governor_tracker);
  const Eigen::Vector2d z_dot = Accelerations(governor_robot, g.torques);
  Reference ref = UnicycleReference(state.governor, z_dot.x(), z_dot.y());
  ref.stationary = false;
  ref.travel = g.mode == TrackingMode::kReverse ? -1 : 1;
  state.governor = StepRobot(governor_robot, state.governor, g.torques, {}, sample_time_s, 1);
  return ref;
}

OnboardOutput StepOnboard(const OnboardModel& model, int self_id, OnboardState& state,
                          const OnboardInput& input) {
  return StepOnboard(model, self_id, state, input, nullptr, nullptr);
}

OnboardOutput StepOnboard(const OnboardModel& model, int self_id, OnboardState& state,
                          const OnboardInput& input, NavigationLaw* navigation,
                          TrackingController* tracking) {
  const double dt = model.navigation.sample_time_s;
  const ScheduleSteps steps = ToSteps(model.schedule, dt);
  const SchedulePosition at = LocateStep(steps, input.step);
  OnboardOutput out;
  out.phase = at.phase;

  // Stage 1: the hold heading points along the first navigation segment,
  // i.e. the formation force on the agent at its initial position.
  if (!state.initialised) {
    state.initialised = true;
    const Vec2 f =
        navigation
            ? navigation->Force(NavigationInput{input.step, static_cast<double>(input.step) * dt,
                                                self_id, input.team, &model.navigation},
                                state.agent, state.centre)
            : FormationForce(model.navigation.formation, model.navigation.agent.charge_C, self_id,
                             state.agent.p_m, state.centre.p_m, input.team);
    if (f.norm() > 1e-9) state.heading_hold_rad = std::atan2(f.y(), f.x());
    state.reference = StationaryReference(input.pose.x_m, input.pose.y_m, state.heading_hold_rad);
    state.curve = state.reference;
  }

  // Stage 2: navigation layer.
  switch (at.phase) {
    case OnboardPhase::kHold:
    case OnboardPhase::kCatchUp:
      break;
    case OnboardPhase::kReset: {
      // Re-initialise the agent from the robot's actual pose and velocity.
      state.agent.p_m = Vec2(input.pose.x_m, input.pose.y_m);
      state.agent.v_mps =
          input.pose.v_mps * Vec2(std::cos(input.pose.theta_rad), std::sin(input.pose.theta_rad));
      if (model.schedule.join == BatchJoin::kContinuous) {
        // The agent lives on navigation time, the robot on the stretched
        // time base: the same motion is ContinuousTimeScale times faster.
        state.agent.v_mps *= ContinuousTimeScale(model.schedule);
        state.join_pose = input.pose;
        // The virtual robot of the governed reference restarts from the
        // robot's actual state and tracker memory.
        state.governor = input.pose;
        state.governor_tracker = state.tracker;
      }
      state.waypoints[0] = {state.agent.p_m, state.agent.v_mps};
      state.waypoint_count = 1;
      out.batch_started = true;
      break;
    }
    case OnboardPhase::kGenerate: {
      // A robot whose first sample falls inside a batch (it started late or
      // missed the reset) has no batch to extend: it holds until the next
      // reset re-initialises its agent.
      if (state.waypoint_count == 0) break;
      if (navigation) {
        navigation->Step({input.step, static_cast<double>(input.step) * dt, self_id, input.team,
                          &model.navigation},
                         state.agent, state.centre);
      } else {
        SafetyCounts safety;
        StepNavigation(model.navigation, self_id, input.team, state.agent, state.centre, safety);
        state.safety_samples_modified += safety.stages_modified > 0;
        state.safety_samples_infeasible += safety.stages_infeasible > 0;
      }
      if (at.j % steps.waypoint == 0 && state.waypoint_count <= kMaxWaypointsPerBatch) {
        state.waypoints[state.waypoint_count++] = {state.agent.p_m, state.agent.v_mps};
      }
      break;
    }
  }

  // Stage 3: reference. During generation and catch-up it runs one waypoint
  // period behind the navigation layer; once past the last waypoint it stops
  // there (stationary, enabling the heading mode).
  if (model.schedule.join == BatchJoin::kContinuous) {
    if (at.phase != OnboardPhase::kHold && state.waypoint_count > 0) {
      const double f = model.schedule.governor_torque_fraction;
      if (f > 0.0) {
        state.curve =
            ContinuousBatchReference(state, model.schedule, dt, static_cast<double>(at.j) * dt,
                                     model.robot.max_turn_rate_radps, state.curve.theta_rad);
        state.reference = GovernedReference(model.tracking, GovernorRobot(model.robot, f),
                                            state.curve, dt, state);
      } else {
        state.reference =
            ContinuousBatchReference(state, model.schedule, dt, static_cast<double>(at.j) * dt,
                                     model.robot.max_turn_rate_radps);
      }
    }
  } else if ((at.phase == OnboardPhase::kGenerate || at.phase == OnboardPhase::kCatchUp) &&
             state.waypoint_count > 0) {
    const double tau = static_cast<double>(at.j - steps.waypoint) * dt;
    const double end =
        static_cast<double>(state.waypoint_count - 1) * model.schedule.waypoint_period_s;
    if (tau < end) {
      state.reference =
          WaypointReference(state, model.schedule.waypoint_period_s, tau, state.reference.theta_rad,
                            model.robot.max_turn_rate_radps);
    } else {
      const NavWaypoint& w = state.waypoints[state.waypoint_count - 1];
      state.reference = StationaryReference(w.p_m.x(), w.p_m.y(), state.reference.theta_rad);
    }
  }
  out.reference = state.reference;

  // Stage 4: sliding-mode tracking (or the robot's own controller).
  if (tracking) {
    out.tracking = tracking->Compute({input.step, static_cast<double>(input.step) * dt, self_id,
                                      input.pose, state.reference, &model.robot, dt});
  } else {
    out.tracking =
        ComputeTracking(model.tracking, model.robot, input.pose, state.reference, state.tracker);
  }
  out.published = {self_id, state.agent.p_m, state.agent.v_mps};
  return out;
}

}  // namespace formation
