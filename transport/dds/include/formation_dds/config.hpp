// Cyclone DDS configuration for loopback-only runs.
#pragma once

#include <string>

namespace formation::dds {

// The largest max_participants LoopbackConfigXml accepts. Cyclone's default
// ports are 7400 + 250 * domain + 10 + 2 * participant_index (+1 for data),
// so participant indices above 119 would spill into the next domain's ports.
inline constexpr int kMaxLoopbackParticipants = 120;

// A Cyclone DDS XML configuration (one <CycloneDDS> element, for any domain
// id) for runs where every process is on this host:
//   - General/Interfaces/NetworkInterface name="lo", AllowMulticast false:
//     nothing leaves the machine; discovery is unicast;
//   - Discovery/ParticipantIndex auto with MaxAutoParticipantIndex =
//     max_participants - 1: each process (each Cyclone domain instance, not
//     each participant) picks a free index; Cyclone's default of 9 made the
//     11th process of a run fail with "Failed to find a free participant index";
//   - Discovery/Peers/Peer 127.0.0.1: the unicast discovery target; Cyclone
//     probes the ports of every index up to MaxAutoParticipantIndex;
//   - Discovery/EnableTopicDiscoveryEndpoints true: lets inspection tools find
//     topics and their types (dds_find_topic, dds_get_typeinfo);
//   - Tracing: warnings and errors to stderr (Cyclone is silent by default,
//     which hides e.g. a participant-index shortage).
// max_participants is the number of DDS processes that may run at once on this
// host in the run's domain, tools included (e.g. robots + world + planner + a
// few spare); use the same value in every process. Throws std::invalid_argument
// outside [1, kMaxLoopbackParticipants].
//
// How nodes use it: before creating their participant, nodes call
// ConfigureLoopbackIfUnset(n), which does
//   setenv("CYCLONEDDS_URI", LoopbackConfigXml(n).c_str(), 1)
// only if CYCLONEDDS_URI is unset or empty: the inline XML becomes the
// configuration unless the user set CYCLONEDDS_URI (which then wins entirely: to extend rather than
// replace, point it at "file:///.../transport/config/loopback.xml,<more XML>", as CYCLONEDDS_URI
// accepts a comma-separated list of files and XML fragments). transport/config/loopback.xml is the
// same configuration as a file for scripts and tools (ddsperf), with MaxAutoParticipantIndex 100.
std::string LoopbackConfigXml(int max_participants);

// Sets CYCLONEDDS_URI to LoopbackConfigXml(max_participants) unless it is
// already set and non-empty.
// Returns true if it set it. Call it before the first participant is created
// and before other threads start (setenv is not thread-safe). Throws
// std::system_error if setenv fails.
bool ConfigureLoopbackIfUnset(int max_participants);

}  // namespace formation::dds
