// Conversions between std::chrono durations and Cyclone's dds_duration_t.
#pragma once

#include <dds/dds.h>

#include <chrono>

namespace formation::dds {

using Duration = std::chrono::nanoseconds;

// "Wait forever" / "no deadline": maps to DDS_INFINITY.
inline constexpr Duration kInfinite = Duration::max();

// std::chrono -> dds_duration_t. kInfinite maps to DDS_INFINITY and negative
// durations to 0.
constexpr dds_duration_t ToDdsDuration(Duration d) noexcept {
  if (d == kInfinite) return DDS_INFINITY;
  if (d.count() < 0) return 0;
  return static_cast<dds_duration_t>(d.count());
}

// Absolute time `d` from now on Cyclone's clock (dds_time()), DDS_NEVER for kInfinite.
inline dds_time_t DeadlineFromNow(Duration d) noexcept {
  if (d == kInfinite) return DDS_NEVER;
  const dds_time_t now = dds_time();
  const dds_duration_t rel = ToDdsDuration(d);
  return (rel >= DDS_NEVER - now) ? DDS_NEVER : now + rel;
}

}  // namespace formation::dds
