// Planning layer: the force laws that drive the virtual centre (Eq. 4).
#pragma once

#include <vector>

#include "formation/types.hpp"

namespace formation {

enum class CentreLawKind : std::uint8_t {
  kNone = 0,        ///< f = 0: the centre stays where it is (Fig. 2)
  kConstant = 1,    ///< f = force_N (Fig. 4: (2, 2))
  kSinusoidal = 2,  ///< f = (force_x, amplitude sin(x_cv / length)) (Fig. 3)
  kWaypoints = 3,   ///< steered through waypoints with a bounded force
};

/// Force law of the virtual centre, set by the planner.
struct CentreLaw {
  CentreLawKind kind = CentreLawKind::kNone;
  Vec2 force_N = Vec2::Zero();     ///< constant force; for sinusoidal, x component [N]
  double amplitude_N = 0.0;        ///< sinusoidal: amplitude of the y force [N]
  double length_m = 1.0;           ///< sinusoidal: f_y = amplitude sin(x_cv / length) [m]
  std::vector<Vec2> waypoints_m;   ///< waypoint law: the points to visit, in order [m]
  double waypoint_gain_Npm = 4.0;  ///< waypoint law: f = gain (w - c), then bounded [N/m]
  double max_force_N = 8.0;        ///< waypoint law: bound on |f| [N]
  double waypoint_tolerance_m =
      0.2;  ///< waypoint law: switch to the next one inside this radius [m]
};

/// State of the virtual centre (the point mass of Eq. 4).
struct CentreState {
  Vec2 p_m = Vec2::Zero();
  Vec2 v_mps = Vec2::Zero();
  int waypoint_index = 0;  ///< waypoint law: index of the waypoint being approached
};

/// f_cvdes: the planner's force on the centre, a function of its state.
Vec2 DesiredCentreForce(const CentreLaw& law, const CentreState& centre);

/// Waypoint law: advances waypoint_index past every waypoint within tolerance.
void AdvanceWaypoint(const CentreLaw& law, CentreState& centre);

}  // namespace formation
