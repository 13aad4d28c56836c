// A simulated radio channel between the navigation agents (docs/radio.md):
// limited range, independent message loss and a fixed latency, all seeded.
// Off by default; with it off the exchange is the lossless one of team.hpp.
//
// Whether receiver i hears the state sender j sent at step s is a pure
// function of (seed, s, i, j) and the distance between the two agents'
// states sent at s: no generator state, so the order in which links are
// evaluated never matters, and the single-process simulator, a robot
// process and the world evaluate the same link to the same answer.
//
// Steps: "the state sent at step s" is what a robot published after its
// step s, i.e. the exchange in effect at the start of sample s + 1 (the
// initial states are sent at step -1). With latency L, what a receiver
// hears at step k is what was sent at step k - 1 - L.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "formation/navigation.hpp"

namespace formation {

/// The channel's constant definition (scenario keys network.radio.*).
struct RadioParams {
  bool enabled = false;  ///< off (default): the lossless exchange, every peer heard at once
  double range_m = std::numeric_limits<double>::infinity();  ///< heard when closer than this [m]
  double loss_probability = 0.0;  ///< chance that one message on one link is lost [-], in [0, 1]
  int latency_samples = 0;        ///< heard at step k: the state sent at k - 1 - L [samples]
  std::uint64_t seed = 0;         ///< seed of the loss draws [-]
  double peer_timeout_s = 1.0;    ///< a peer not heard from for longer is forgotten [s], > 0
};

/// What happened to one message on one link.
enum class LinkOutcome : std::uint8_t {
  kDelivered = 0,
  kOutOfRange = 1,  ///< the agents were range_m or farther apart when it was sent
  kLost = 2,        ///< in range, lost by the loss draw
};

/// Uniform draw in [0, 1) of the message sent at `sent_step` from
/// `sender_id` to `receiver_id` (SplitMix64 of the tuple).
double LinkDraw(std::uint64_t seed, long long sent_step, int receiver_id, int sender_id);

/// The channel's verdict on one message: out of range when the positions
/// the two agents published at `sent_step` are range_m or more apart, else
/// lost when LinkDraw < loss_probability, else delivered.
LinkOutcome EvaluateLink(const RadioParams& radio, long long sent_step, int receiver_id,
                         const Vec2& receiver_p_m, int sender_id, const Vec2& sender_p_m);

/// Samples of silence after which a peer is forgotten: a peer last heard
/// at step r is forgotten at the first step k with k - r > this, i.e. once
/// (k - r) dt exceeds peer_timeout_s.
long long TimeoutSamples(const RadioParams& radio, double sample_time_s);

/// One peer as a receiver last heard it.
struct PeerEntry {
  PeerState state;           ///< the state as sent
  long long sent_step = 0;   ///< step at which it was sent
  long long heard_step = 0;  ///< step at which it arrived (sent_step + 1 + latency)
};

/// What one receiver knows of its peers: the last state heard from each,
/// ascending id; never itself. Starts empty.
struct PeerView {
  std::vector<PeerEntry> peers;
};

/// Per-link counts of one receiver's updates (all zero-initialised by the
/// caller); any may be null.
struct LinkTally {
  long long* delivered = nullptr;     ///< indexed by the sender's index
  long long* out_of_range = nullptr;  ///< in `sender_index`'s numbering
  long long* lost = nullptr;
  long long* stale = nullptr;
  long long* forgotten = nullptr;
};

/// One receiver's update at step k:
///   1. every message of `sent` (the exchange sent at step k - 1 - L, in
///      ascending id like every exchange, may hold the receiver itself;
///      empty when nothing is in flight yet) from a peer is passed through EvaluateLink with the
///      receiver's own state in `sent`; a delivered one replaces the
///      peer's entry. A receiver absent from `sent` hears nothing.
///   2. peers silent for more than TimeoutSamples are forgotten (dropped
///      from the view).
///   3. entries sent before k - 1 are counted stale: they are what the
///      receiver uses at step k although newer states exist.
/// `sender_index(id)` maps a robot id to its column in the tally; it is only
/// called when `tally` is given.
template <typename SenderIndex>
void ReceiveStep(const RadioParams& radio, long long timeout_samples, long long step, int self_id,
                 std::span<const PeerState> sent, PeerView& view, const LinkTally& tally,
                 SenderIndex&& sender_index);

/// The team a receiver steps on: its own current state and every peer of
/// its view, ascending id (the shape of the lossless exchange).
void ComposeTeam(const PeerView& view, const PeerState& self, std::vector<PeerState>& team);

// ---------------------------------------------------------------------------
// Counts over a run
// ---------------------------------------------------------------------------

/// Per-link counts of a run: N x N matrices, row = receiver, column =
/// sender, both in the order of `robot_ids` (ascending).
struct RadioCounts {
  std::vector<int> robot_ids;
  std::vector<long long> delivered, out_of_range, lost, stale, forgotten;

  explicit RadioCounts(std::vector<int> ids = {});
  size_t size() const { return robot_ids.size(); }
  /// Column of robot `id` (ids are sorted); -1 if unknown.
  int IndexOf(int id) const;
  /// The tally of receiver row `row`.
  LinkTally Row(size_t row);
  static long long Total(const std::vector<long long>& matrix);
};

/// The channel as a whole team runs it in one process (formation_sim):
/// the messages in flight, every member's view, the counts. Members are
/// addressed by their index in the scenario's robots (ascending id).
class TeamRadio {
 public:
  TeamRadio() = default;
  TeamRadio(const RadioParams& radio, double sample_time_s, std::vector<int> robot_ids);

  bool enabled() const { return radio_.enabled; }

  /// At step k: records `exchange` (the states in effect at the start of
  /// sample k, i.e. sent at k - 1: one per active member) and updates the
  /// view of every member in it with what arrives at k.
  void Receive(long long step, std::span<const PeerState> exchange);

  /// Member i's team at this step: its own state `self` and its view.
  std::span<const PeerState> Team(size_t member, const PeerState& self);

  const PeerView& view(size_t member) const { return views_[member]; }
  const RadioCounts& counts() const { return counts_; }
  const RadioParams& params() const { return radio_; }

 private:
  RadioParams radio_;
  long long timeout_samples_ = 0;
  std::vector<std::vector<PeerState>> in_flight_;  ///< ring of latency + 1 exchanges
  std::vector<PeerView> views_;
  RadioCounts counts_;
  std::vector<PeerState> team_;  ///< Team's buffer
};

/// The channel as one robot process runs it: the exchanges in flight and
/// its own view, fed with what the lossless exchange would hand it (e.g. a
/// relayed tick). Gives the robot the team TeamRadio gives the same member.
class RobotRadio {
 public:
  RobotRadio() = default;
  RobotRadio(const RadioParams& radio, double sample_time_s, int self_id, size_t team_size);

  bool enabled() const { return radio_.enabled; }

  /// At step k: `exchange` holds the states in effect at the start of
  /// sample k (sent at k - 1, every active robot's, this one's included);
  /// returns the team this robot steps on, with `self` as its entry.
  std::span<const PeerState> Receive(long long step, std::span<const PeerState> exchange,
                                     const PeerState& self);

  const PeerView& view() const { return view_; }

 private:
  RadioParams radio_;
  long long timeout_samples_ = 0;
  int self_id_ = 0;
  std::vector<std::vector<PeerState>> in_flight_;  ///< ring of latency + 1 exchanges
  PeerView view_;
  std::vector<PeerState> team_;
};

// ---------------------------------------------------------------------------

template <typename SenderIndex>
void ReceiveStep(const RadioParams& radio, long long timeout_samples, long long step, int self_id,
                 std::span<const PeerState> sent, PeerView& view, const LinkTally& tally,
                 SenderIndex&& sender_index) {
  const long long sent_step = step - 1 - radio.latency_samples;
  auto bump = [&](long long* row, int id) {
    if (row) ++row[sender_index(id)];
  };
  const PeerState* self = nullptr;
  for (const PeerState& s : sent) {
    if (s.robot_id == self_id) self = &s;
  }
  if (self) {
    size_t at = 0;
    for (const PeerState& s : sent) {
      if (s.robot_id == self_id) continue;
      const LinkOutcome outcome =
          EvaluateLink(radio, sent_step, self_id, self->p_m, s.robot_id, s.p_m);
      if (outcome == LinkOutcome::kOutOfRange) {
        bump(tally.out_of_range, s.robot_id);
        continue;
      }
      if (outcome == LinkOutcome::kLost) {
        bump(tally.lost, s.robot_id);
        continue;
      }
      bump(tally.delivered, s.robot_id);
      // `sent` and the view are both in ascending id: one forward walk.
      while (at < view.peers.size() && view.peers[at].state.robot_id < s.robot_id) ++at;
      const PeerEntry entry{s, sent_step, step};
      if (at < view.peers.size() && view.peers[at].state.robot_id == s.robot_id) {
        view.peers[at] = entry;
      } else {
        view.peers.insert(view.peers.begin() + static_cast<std::ptrdiff_t>(at), entry);
      }
    }
  }
  size_t kept = 0;
  for (size_t i = 0; i < view.peers.size(); ++i) {
    const PeerEntry& e = view.peers[i];
    if (step - e.heard_step > timeout_samples) {
      bump(tally.forgotten, e.state.robot_id);
      continue;
    }
    if (e.sent_step < step - 1) bump(tally.stale, e.state.robot_id);
    view.peers[kept++] = e;
  }
  view.peers.resize(kept);
}

}  // namespace formation
