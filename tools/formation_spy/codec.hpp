// JSON <-> the project's DDS samples (idl/formation.idl). Field names are the
// IDL's, in IDL order; doubles are written with the shortest representation
// that reads back to the same bits (non-finite values become null, read back
// as NaN); booleans are true/false, strings are strings, sequences arrays.
// The enum fields (EnumNames) are written by name ("mode": "forward",
// "law_kind": "waypoints"); reading takes the name or the number.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common.hpp"
#include "formation.h"

namespace formation::spy {

/// The names of an enum field's values, indexed by value (empty for a field
/// that is no enum): RobotOutput.mode (forward, reverse, heading),
/// RobotOutput.zone_phase (never_inside, inside, left), Obstacle.shape
/// (rectangle, circle), Mission.law_kind (none, constant, sinusoidal,
/// waypoints). A value past the list is written as its number.
std::span<const char* const> EnumNames(std::string_view field);

Json ToJson(const formation_msgs_RobotPose& p);
Json ToJson(const formation_msgs_RelayedState& r);
Json ToJson(const formation_msgs_WorldTick& t);
Json ToJson(const formation_msgs_RobotOutput& o);
Json ToJson(const formation_msgs_Obstacle& o);
Json ToJson(const formation_msgs_ObstacleSet& s);
Json ToJson(const formation_msgs_Waypoint& w);
Json ToJson(const formation_msgs_Mission& m);
Json ToJson(const formation_msgs_Ready& r);

/// The key fields only ({} for the unkeyed topics): what a state-change
/// sample (valid_data false) carries.
Json KeyJson(const formation_msgs_WorldTick&);
Json KeyJson(const formation_msgs_RobotOutput& o);
Json KeyJson(const formation_msgs_ObstacleSet&);
Json KeyJson(const formation_msgs_Mission&);
Json KeyJson(const formation_msgs_Ready& r);

/// A sample decoded from JSON, with the storage its sequences point into
/// (the sample is valid as long as the Owned object lives and is not moved).
template <class T>
struct Owned {
  T sample{};
};
template <>
struct Owned<formation_msgs_WorldTick> {
  formation_msgs_WorldTick sample{};
  std::vector<formation_msgs_RobotPose> robots;
  std::vector<formation_msgs_RelayedState> relayed;
};
template <>
struct Owned<formation_msgs_ObstacleSet> {
  formation_msgs_ObstacleSet sample{};
  std::vector<formation_msgs_Obstacle> obstacles;
};
template <>
struct Owned<formation_msgs_Mission> {
  formation_msgs_Mission sample{};
  std::vector<formation_msgs_Waypoint> waypoints;
};

/// Decodes a sample written by ToJson (every field required; unknown fields
/// ignored). Throws std::runtime_error naming the field on a missing or
/// mistyped field, an over-long string or an over-long sequence. `key_only`:
/// only the key fields are required (state changes), the rest are zero.
void FromJson(const Json& j, Owned<formation_msgs_WorldTick>& out, bool key_only = false);
void FromJson(const Json& j, Owned<formation_msgs_RobotOutput>& out, bool key_only = false);
void FromJson(const Json& j, Owned<formation_msgs_ObstacleSet>& out, bool key_only = false);
void FromJson(const Json& j, Owned<formation_msgs_Mission>& out, bool key_only = false);
void FromJson(const Json& j, Owned<formation_msgs_Ready>& out, bool key_only = false);

}  // namespace formation::spy
