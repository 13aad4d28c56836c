#include "formation_transport/endpoint.hpp"

#include <algorithm>
#include <chrono>
#include <thread>

#include "formation_transport/error.hpp"

namespace formation::transport::detail {
namespace {

// Poll period of WaitForMatched. Matching takes 0.07 s (4 robots) to 1.5 s
// (32 robots) here, so a millisecond of latency does not matter, and polling
// leaves the entity's status mask and listener alone. (Attaching the entity
// to a waitset does not work: it triggers on *any* pending status in its mask,
// e.g. an unread REQUESTED_INCOMPATIBLE_QOS, and would spin.)
constexpr std::chrono::milliseconds kPollPeriod{1};

}  // namespace

uint32_t MatchedCount(dds_entity_t endpoint, EndpointKind kind) {
  if (kind == EndpointKind::kWriter) {
    dds_publication_matched_status_t s{};
    Check(dds_get_publication_matched_status(endpoint, &s), "dds_get_publication_matched_status");
    return s.current_count;
  }
  dds_subscription_matched_status_t s{};
  Check(dds_get_subscription_matched_status(endpoint, &s), "dds_get_subscription_matched_status");
  return s.current_count;
}

bool WaitForMatched(dds_entity_t endpoint, EndpointKind kind, uint32_t count, Duration timeout) {
  const dds_time_t deadline = DeadlineFromNow(timeout);
  for (;;) {
    if (MatchedCount(endpoint, kind) >= count) return true;
    const dds_time_t now = dds_time();
    if (now >= deadline) return false;
    const auto remaining = std::chrono::nanoseconds(deadline - now);
    std::this_thread::sleep_for(std::min<std::chrono::nanoseconds>(remaining, kPollPeriod));
  }
}

}  // namespace formation::transport::detail
