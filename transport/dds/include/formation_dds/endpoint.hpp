// Status helpers shared by Writer<T> and Reader<T> (untyped, in endpoint.cpp),
// and the participants of the endpoints matched with one.
#pragma once

#include <dds/dds.h>

#include <array>
#include <cstdint>
#include <vector>

#include "formation_dds/duration.hpp"

namespace formation::dds {

/// A DDS participant's GUID prefix + entity id, as in the built-in topics.
using ParticipantGuid = std::array<std::uint8_t, 16>;

/// The participant of each reader matched with `writer`, one entry per
/// matched reader (dds_get_matched_subscriptions).
std::vector<ParticipantGuid> MatchedSubscriptionParticipants(dds_entity_t writer);
/// The participant of each writer matched with `reader`, one entry per
/// matched writer (dds_get_matched_publications).
std::vector<ParticipantGuid> MatchedPublicationParticipants(dds_entity_t reader);
/// The key of `participant` itself, as in those lists.
ParticipantGuid GuidOf(dds_entity_t participant);

}  // namespace formation::dds

namespace formation::dds::detail {

enum class EndpointKind { kWriter, kReader };

// current_count of the publication (writer) / subscription (reader) matched status.
uint32_t MatchedCount(dds_entity_t endpoint, EndpointKind kind);

// Blocks until MatchedCount >= count or the timeout expires (polls every
// millisecond; see endpoint.cpp for why not a waitset); returns whether the
// count was reached.
bool WaitForMatched(dds_entity_t endpoint, EndpointKind kind, uint32_t count, Duration timeout);

}  // namespace formation::dds::detail
