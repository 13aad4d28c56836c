// A Foxglove WebSocket protocol server (subprotocol foxglove.websocket.v1,
// JSON message encoding) that also serves a few static files over HTTP on
// the same port (docs/viewer.md). Built on Boost.Beast; the Beast types stay
// in foxglove_server.cpp.
//
// Data flow: the producer (the DDS thread) calls Publish() with the latest
// sample of an instance of a channel; the server keeps only the latest
// sample per (channel, instance) and a sequence number. Its own I/O thread
// wakes every pump_period_s and sends every client, for each of its
// subscriptions, the instances that changed since that client last got
// them, in time order: a client's messages on one channel never go back in
// time (one stamped before the last sent on its channel is not sent; a sim
// time that goes back, a new run, starts a new timeline). A subscribe is
// answered at once with what its channels hold; time frames go to a client
// only once it has a subscription. A payload is kept once however many
// clients' queues hold it (each frame's 13-byte header is the client's).
// A client whose
// send queue holds more than client_queue_bytes is skipped (it gets the
// latest state once it has drained); one that stays over the limit for
// stall_timeout_s is disconnected. Publish() never waits for a client, so a
// slow browser can neither slow the producer nor grow the server's memory
// beyond max_clients * client_queue_bytes.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace formation::spy::foxglove {

/// One advertised channel.
struct ChannelSpec {
  std::string topic;        ///< e.g. "formation/world_tick"
  std::string schema_name;  ///< e.g. "formation_msgs::WorldTick", "foxglove.SceneUpdate"
  std::string schema;       ///< JSON Schema of the messages (text)
};

/// A file served over HTTP (GET path).
struct StaticFile {
  std::string path;          ///< "/", "/viewer.js", ...
  std::string content_type;  ///< "text/html; charset=utf-8", ...
  std::string_view body;     ///< must outlive the server
};

struct ServerParams {
  std::string bind = "127.0.0.1";                ///< address to listen on
  int port = 8765;                               ///< TCP port (0: any free port)
  std::string name = "formation_spy serve";      ///< serverInfo name
  int max_clients = 64;                          ///< WebSocket clients at once; more get HTTP 503
  std::size_t client_queue_bytes = 1u << 20;     ///< per client: skip sending above this [bytes]
  double stall_timeout_s = 5.0;                  ///< over the queue limit this long: dropped [s]
  std::size_t max_client_message_bytes = 65536;  ///< larger client messages: error status [bytes]
  std::size_t max_frame_bytes = 1u << 20;  ///< larger client frames: connection closed [bytes]
  double pump_period_s = 0.01;             ///< how often clients are sent what changed [s]
};

/// Counters, for the exit summary and the tests.
struct ServerStats {
  long long clients_now = 0;      ///< WebSocket clients connected
  long long clients_total = 0;    ///< WebSocket clients accepted so far
  long long clients_refused = 0;  ///< over max_clients or without the subprotocol
  long long clients_dropped = 0;  ///< disconnected for a full send queue
  long long messages_sent = 0;    ///< message-data frames queued to clients
  long long skipped_pumps = 0;    ///< times a client was skipped for a full queue
  long long bad_client_msgs = 0;  ///< malformed, unknown or oversized client messages
  long long http_requests = 0;    ///< plain HTTP requests answered
  long long behind_channel = 0;   ///< not sent: stamped before the last sent on the channel
};

/// The live page (tools/viewer/: index.html, viewer.js, viewer.css),
/// compiled into the program (ws_embed.cmake), so nothing is read or
/// fetched at run time.
std::vector<StaticFile> ViewerFiles();

class Server {
 public:
  Server(ServerParams params, std::vector<ChannelSpec> channels, std::vector<StaticFile> files);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// Binds, listens and starts the I/O thread. Throws std::runtime_error
  /// (e.g. the port is taken).
  void Start();
  /// Closes every connection and joins the I/O thread (also the destructor).
  void Stop();
  /// The port listened on (after Start; useful with port 0).
  int port() const;

  /// Channel ids are the indices into `channels` given to the constructor.
  /// Replaces the latest message of instance `key` of `channel`, stamped
  /// with `time_ns` (sim time). Thread-safe, never blocks on a client.
  void Publish(int channel, long long key, std::uint64_t time_ns, std::string payload);
  /// Whether any client is subscribed to `channel` (lets the producer skip
  /// encoding messages nobody wants).
  bool HasSubscribers(int channel) const;
  /// The current sim time, sent as binary time frames (capability "time").
  void SetTime(std::uint64_t time_ns);

  ServerStats Stats() const;

  struct Impl;  ///< the Beast side (foxglove_server.cpp)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace formation::spy::foxglove
