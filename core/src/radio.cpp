#include "formation/radio.hpp"

#include <algorithm>
#include <cmath>

namespace formation {

namespace {

/// SplitMix64's output function: a bijection of 64-bit words whose output
/// bits each depend on every input bit.
std::uint64_t Mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace

double LinkDraw(std::uint64_t seed, long long sent_step, int receiver_id, int sender_id) {
  // Each field is folded in through its own round, so (s, i, j) and
  // (s, j, i) give unrelated draws.
  std::uint64_t h = Mix(seed);
  h = Mix(h ^ static_cast<std::uint64_t>(sent_step));
  h = Mix(h ^ static_cast<std::uint64_t>(static_cast<std::uint32_t>(receiver_id)));
  h = Mix(h ^ static_cast<std::uint64_t>(static_cast<std::uint32_t>(sender_id)));
  return static_cast<double>(h >> 11) * 0x1.0p-53;  // 53 bits: exactly representable
}

LinkOutcome EvaluateLink(const RadioParams& radio, long long sent_step, int receiver_id,
                         const Vec2& receiver_p_m, int sender_id, const Vec2& sender_p_m) {
  const double dx = receiver_p_m.x() - sender_p_m.x(), dy = receiver_p_m.y() - sender_p_m.y();
  if (!(std::sqrt(dx * dx + dy * dy) < radio.range_m)) return LinkOutcome::kOutOfRange;
  if (radio.loss_probability > 0.0 &&
      LinkDraw(radio.seed, sent_step, receiver_id, sender_id) < radio.loss_probability) {
    return LinkOutcome::kLost;
  }
  return LinkOutcome::kDelivered;
}

long long TimeoutSamples(const RadioParams& radio, double sample_time_s) {
  // The small tolerance keeps a timeout meant as a whole number of samples
  // (0.5 s at 0.01 s) from losing one to the rounding of the division.
  return static_cast<long long>(std::floor(radio.peer_timeout_s / sample_time_s + 1e-9));
}

void ComposeTeam(const PeerView& view, const PeerState& self, std::vector<PeerState>& team) {
  team.clear();
  bool self_placed = false;
  for (const PeerEntry& e : view.peers) {
    if (!self_placed && self.robot_id < e.state.robot_id) {
      team.push_back(self);
      self_placed = true;
    }
    team.push_back(e.state);
  }
  if (!self_placed) team.push_back(self);
}

RadioCounts::RadioCounts(std::vector<int> ids) : robot_ids(std::move(ids)) {
  const size_t n = robot_ids.size() * robot_ids.size();
  for (std::vector<long long>* m : {&delivered, &out_of_range, &lost, &stale, &forgotten}) {
    m->assign(n, 0);
  }
}

int RadioCounts::IndexOf(int id) const {
  const auto it = std::lower_bound(robot_ids.begin(), robot_ids.end(), id);
  return it != robot_ids.end() && *it == id ? static_cast<int>(it - robot_ids.begin()) : -1;
}

LinkTally RadioCounts::Row(size_t row) {
  const size_t at = row * size();
  return {&delivered[at], &out_of_range[at], &lost[at], &stale[at], &forgotten[at]};
}

long long RadioCounts::Total(const std::vector<long long>& matrix) {
  long long sum = 0;
  for (long long x : matrix) sum += x;
  return sum;
}

TeamRadio::TeamRadio(const RadioParams& radio, double sample_time_s, std::vector<int> robot_ids)
    : radio_(radio),
      timeout_samples_(TimeoutSamples(radio, sample_time_s)),
      in_flight_(static_cast<size_t>(radio.latency_samples) + 1),
      views_(robot_ids.size()),
      counts_(robot_ids) {
  for (std::vector<PeerState>& slot : in_flight_) slot.reserve(robot_ids.size());
  for (PeerView& v : views_) v.peers.reserve(robot_ids.size());
  team_.reserve(robot_ids.size());
}

void TeamRadio::Receive(long long step, std::span<const PeerState> exchange) {
  if (!radio_.enabled) return;
  // The ring holds the exchanges sent at k-1-L .. k-1; the one sent at s
  // sits at (s + 1) mod (L + 1).
  const long long slots = static_cast<long long>(in_flight_.size());
  in_flight_[static_cast<size_t>(step % slots)].assign(exchange.begin(), exchange.end());
  const long long sent_step = step - 1 - radio_.latency_samples;
  std::span<const PeerState> arriving;
  if (sent_step >= -1) arriving = in_flight_[static_cast<size_t>((sent_step + 1) % slots)];
  auto index = [this](int id) { return counts_.IndexOf(id); };
  // The receivers: the members that publish at this step (the active ones).
  for (const PeerState& receiver : exchange) {
    const int i = counts_.IndexOf(receiver.robot_id);
    if (i < 0) continue;
    ReceiveStep(radio_, timeout_samples_, step, receiver.robot_id, arriving,
                views_[static_cast<size_t>(i)], counts_.Row(static_cast<size_t>(i)), index);
  }
}

RobotRadio::RobotRadio(const RadioParams& radio, double sample_time_s, int self_id,
                       size_t team_size)
    : radio_(radio),
      timeout_samples_(TimeoutSamples(radio, sample_time_s)),
      self_id_(self_id),
      in_flight_(static_cast<size_t>(radio.latency_samples) + 1) {
  for (std::vector<PeerState>& slot : in_flight_) slot.reserve(team_size);
  view_.peers.reserve(team_size);
  team_.reserve(team_size);
}

std::span<const PeerState> RobotRadio::Receive(long long step, std::span<const PeerState> exchange,
                                               const PeerState& self) {
  // The same ring as TeamRadio's: the exchange sent at s at (s + 1) mod (L + 1).
  const long long slots = static_cast<long long>(in_flight_.size());
  in_flight_[static_cast<size_t>(step % slots)].assign(exchange.begin(), exchange.end());
  const long long sent_step = step - 1 - radio_.latency_samples;
  std::span<const PeerState> arriving;
  if (sent_step >= -1) arriving = in_flight_[static_cast<size_t>((sent_step + 1) % slots)];
  ReceiveStep(radio_, timeout_samples_, step, self_id_, arriving, view_, LinkTally{},
              [](int) { return 0; });
  ComposeTeam(view_, self, team_);
  return team_;
}

std::span<const PeerState> TeamRadio::Team(size_t member, const PeerState& self) {
  ComposeTeam(views_[member], self, team_);
  return team_;
}

}  // namespace formation
