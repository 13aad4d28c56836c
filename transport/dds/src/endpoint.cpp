#include "formation_dds/endpoint.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <thread>

#include "formation_dds/error.hpp"

namespace formation::dds::detail {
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

}  // namespace formation::dds::detail

namespace formation::dds {
namespace {

// Participant keys of the endpoints matched with `entity`: publications of a
// reader (subscriptions = false) or subscriptions of a writer.
std::vector<ParticipantGuid> MatchedKeys(dds_entity_t entity, bool subscriptions) {
  std::vector<dds_instance_handle_t> handles(64);
  for (;;) {
    const dds_return_t n =
        subscriptions ? dds_get_matched_subscriptions(entity, handles.data(), handles.size())
                      : dds_get_matched_publications(entity, handles.data(), handles.size());
    Check(n, subscriptions ? "dds_get_matched_subscriptions" : "dds_get_matched_publications");
    if (static_cast<std::size_t>(n) <= handles.size()) {
      handles.resize(static_cast<std::size_t>(n));
      break;
    }
    handles.resize(static_cast<std::size_t>(n));  // more than we had room for: again
  }
  std::vector<ParticipantGuid> out;
  for (dds_instance_handle_t h : handles) {
    dds_builtintopic_endpoint_t* data = subscriptions ? dds_get_matched_subscription_data(entity, h)
                                                      : dds_get_matched_publication_data(entity, h);
    if (data == nullptr) continue;  // unmatched in between
    ParticipantGuid key;
    static_assert(sizeof(key) == sizeof(data->participant_key.v));
    std::memcpy(key.data(), data->participant_key.v, key.size());
    dds_builtintopic_free_endpoint(data);
    out.push_back(key);
  }
  return out;
}

}  // namespace

std::vector<ParticipantGuid> MatchedSubscriptionParticipants(dds_entity_t writer) {
  return MatchedKeys(writer, true);
}

std::vector<ParticipantGuid> MatchedPublicationParticipants(dds_entity_t reader) {
  return MatchedKeys(reader, false);
}

ParticipantGuid GuidOf(dds_entity_t participant) {
  dds_guid_t guid;
  Check(dds_get_guid(participant, &guid), "dds_get_guid");
  ParticipantGuid key;
  static_assert(sizeof(key) == sizeof(guid.v));
  std::memcpy(key.data(), guid.v, key.size());
  return key;
}

}  // namespace formation::dds
