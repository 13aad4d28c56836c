// Basic types shared by every layer of the core library.
//
// The core holds the math of the paper and nothing else: no DDS, no threads,
// no I/O. SI units and radians everywhere; names carry units where they
// matter (`_m`, `_mps`, `_N`, `_s`, `_rad`).
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace formation {

using Vec2 = Eigen::Vector2d;

/// Upper bound on obstacles per scenario; lets the per-agent obstacle
/// bookkeeping live in fixed-size storage (no allocation in the step loop).
inline constexpr int kMaxObstacles = 16;

/// Upper bound on robots per scenario (DDS sequences and arrays are sized by it).
inline constexpr int kMaxRobots = 1024;

/// Largest robot id: ids are in [0, kMaxRobotId]. The scenario loader and
/// every receiver of a robot's messages check against this one bound.
inline constexpr int kMaxRobotId = kMaxRobots * 1000 - 1;

/// 2-D cross product (z component of a x b).
inline double Cross(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}

}  // namespace formation
