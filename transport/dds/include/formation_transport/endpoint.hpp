// Status helpers shared by Writer<T> and Reader<T> (untyped, in endpoint.cpp).
#pragma once

#include <dds/dds.h>

#include <cstdint>

#include "formation_transport/duration.hpp"

namespace formation::transport::detail {

enum class EndpointKind { kWriter, kReader };

// current_count of the publication (writer) / subscription (reader) matched status.
uint32_t MatchedCount(dds_entity_t endpoint, EndpointKind kind);

// Blocks until MatchedCount >= count or the timeout expires (polls every
// millisecond; see endpoint.cpp for why not a waitset); returns whether the
// count was reached.
bool WaitForMatched(dds_entity_t endpoint, EndpointKind kind, uint32_t count, Duration timeout);

}  // namespace formation::transport::detail
