#include "foxglove_server.hpp"

#include <algorithm>
#include <array>
#include <utility>  // before Asio: its awaitable.hpp uses std::exchange

#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <thread>

namespace formation::spy::foxglove {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

constexpr const char* kSubprotocol = "foxglove.websocket.v1";
constexpr std::uint8_t kOpMessageData = 0x01;
constexpr std::uint8_t kOpTime = 0x02;
constexpr int kStatusInfo = 0, kStatusWarning = 1, kStatusError = 2;

void PutLe(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

// Whether a Sec-WebSocket-Protocol header (comma-separated list) offers ours.
bool OffersSubprotocol(std::string_view header) {
  while (!header.empty()) {
    const std::size_t comma = header.find(',');
    std::string_view item = header.substr(0, comma);
    while (!item.empty() && (item.front() == ' ' || item.front() == '\t')) item.remove_prefix(1);
    while (!item.empty() && (item.back() == ' ' || item.back() == '\t')) item.remove_suffix(1);
    if (item == kSubprotocol) return true;
    if (comma == std::string_view::npos) break;
    header.remove_prefix(comma + 1);
  }
  return false;
}

struct Slot {
  std::uint64_t seq = 0;
  std::uint64_t time_ns = 0;
  std::shared_ptr<const std::string> payload;
};

}  // namespace

// The latest message of every (channel, instance), shared by the producer
// and the I/O thread.
struct Hub {
  explicit Hub(std::size_t channels)
      : slots(channels), subscribers(new std::atomic<int>[channels]) {
    for (std::size_t i = 0; i < channels; ++i) subscribers[i] = 0;
  }
  mutable std::mutex mutex;
  std::vector<std::map<long long, Slot>> slots;
  std::uint64_t seq = 0;
  std::unique_ptr<std::atomic<int>[]> subscribers;
  std::atomic<std::uint64_t> time_ns{0};
  /// Incremented when the sim time goes back (a new run on the domain):
  /// every client's channels start a new timeline.
  std::atomic<std::uint64_t> timeline{0};

  // The slots of `channel` newer than `after`, in time order (then
  // publication order); returns the newest seq seen.
  std::uint64_t Collect(int channel, std::uint64_t after, std::vector<Slot>& out) const {
    out.clear();
    {
      std::lock_guard lock(mutex);
      if (seq <= after) return after;
      for (const auto& [key, slot] : slots[static_cast<std::size_t>(channel)]) {
        if (slot.seq > after) out.push_back(slot);
      }
      after = seq;
    }
    std::sort(out.begin(), out.end(), [](const Slot& a, const Slot& b) {
      return a.time_ns != b.time_ns ? a.time_ns < b.time_ns : a.seq < b.seq;
    });
    return after;
  }
};

struct Counters {
  std::atomic<long long> clients_now{0}, clients_total{0}, clients_refused{0}, clients_dropped{0},
      messages_sent{0}, skipped_pumps{0}, bad_client_msgs{0}, http_requests{0}, behind_channel{0};
};

class WsSession;

struct Server::Impl {
  Impl(ServerParams p, std::vector<ChannelSpec> c, std::vector<StaticFile> f)
      : params(std::move(p)), channels(std::move(c)), files(std::move(f)), hub(channels.size()) {}

  asio::io_context ioc{1};  // first: destroyed last (sessions hold its sockets)
  ServerParams params;
  std::vector<ChannelSpec> channels;
  std::vector<StaticFile> files;
  Hub hub;
  Counters counters;
  std::optional<tcp::acceptor> acceptor;
  std::optional<asio::steady_timer> pump_timer;
  std::vector<std::shared_ptr<WsSession>> sessions;  // I/O thread only
  std::string server_info;                           // the serverInfo message
  std::string advertise;                             // the advertise message
  std::thread thread;
  int bound_port = 0;

  void DoAccept();
  void SchedulePump();
  void Pump();
  void Unregister(const WsSession* s);
};

// One WebSocket client (all its handlers run on the single I/O thread).
class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(Server::Impl& server, tcp::socket&& socket) : server_(server), ws_(std::move(socket)) {}

  void Run(http::request<http::string_body> req) {
    req_ = std::move(req);                         // must outlive the handshake
    beast::get_lowest_layer(ws_).expires_never();  // the websocket's own timeouts from here on
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(http::field::sec_websocket_protocol, kSubprotocol);
      res.set(http::field::server, "formation_spy serve");
    }));
    ws_.read_message_max(server_.params.max_frame_bytes);
    ws_.async_accept(req_, beast::bind_front_handler(&WsSession::OnAccept, shared_from_this()));
  }

  // Sends what changed since the last pump, unless the send queue is full.
  void Pump(Clock::time_point now) {
    if (closed_) return;
    if (queued_bytes_ > server_.params.client_queue_bytes) {
      if (over_since_ == Clock::time_point{}) over_since_ = now;
      ++server_.counters.skipped_pumps;
      if (now - over_since_ > std::chrono::duration<double>(server_.params.stall_timeout_s)) {
        ++server_.counters.clients_dropped;
        Close();
      }
      return;
    }
    over_since_ = {};
    // Time frames go to a client once it has subscribed: they precede the
    // data they stamp, and a time without data would show a viewer a sim
    // time with nothing at it.
    const std::uint64_t t = server_.hub.time_ns.load();
    if (t != sent_time_ns_ && !subscriptions_.empty()) {
      auto frame = std::make_shared<std::string>();
      frame->push_back(static_cast<char>(kOpTime));
      PutLe(*frame, t, 8);
      Queue(std::move(frame), true);
      sent_time_ns_ = t;
    }
    const std::uint64_t timeline = server_.hub.timeline.load();
    if (timeline != timeline_) {
      timeline_ = timeline;
      for (auto& [sub_id, sub] : subscriptions_) sub.last_time_ns = 0;
    }
    for (auto& [sub_id, sub] : subscriptions_) {
      sub.watermark = server_.hub.Collect(sub.channel, sub.watermark, scratch_);
      for (const Slot& slot : scratch_) {
        // A channel's messages go out in time order (time-series panels
        // read them so): one stamped before what this client was last sent
        // on the channel (a robot's output arriving after a later one of
        // another robot had been sent) is not sent; that robot's next
        // output is.
        if (slot.time_ns < sub.last_time_ns) {
          ++server_.counters.behind_channel;
          continue;
        }
        sub.last_time_ns = slot.time_ns;
        // The 13-byte header is this client's; the payload is shared with
        // every other client it goes to (one copy in memory, however many
        // clients hold it in their queues).
        auto header = std::make_shared<std::string>();
        header->reserve(13);
        header->push_back(static_cast<char>(kOpMessageData));
        PutLe(*header, sub_id, 4);
        PutLe(*header, slot.time_ns, 8);
        Queue(std::move(header), true, slot.payload);
        ++server_.counters.messages_sent;
      }
    }
  }

  void Close() {
    if (closed_) return;
    closed_ = true;
    for (const auto& [id, sub] : subscriptions_) --server_.hub.subscribers[sub.channel];
    subscriptions_.clear();
    out_.clear();
    queued_bytes_ = 0;
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().shutdown(tcp::socket::shutdown_both, ec);
    beast::get_lowest_layer(ws_).socket().close(ec);
    if (registered_) {
      registered_ = false;
      --server_.counters.clients_now;
      server_.Unregister(this);
    }
  }

 private:
  struct Subscription {
    int channel = 0;
    std::uint64_t watermark = 0;     ///< newest hub seq this client has been sent
    std::uint64_t last_time_ns = 0;  ///< stamp of the last message sent on it
  };
  struct Out {
    std::shared_ptr<const std::string> data;
    bool binary = false;
    std::shared_ptr<const std::string> payload;  ///< sent after data in the same frame (or null)
    std::size_t Size() const { return data->size() + (payload ? payload->size() : 0); }
  };

  void OnAccept(beast::error_code ec) {
    if (ec) return;  // handshake failed: nothing registered yet
    registered_ = true;
    ++server_.counters.clients_now;
    ++server_.counters.clients_total;
    server_.sessions.push_back(shared_from_this());
    Queue(std::make_shared<const std::string>(server_.server_info), false);
    Queue(std::make_shared<const std::string>(server_.advertise), false);
    DoRead();
  }

  void DoRead() {
    ws_.async_read(in_, beast::bind_front_handler(&WsSession::OnRead, shared_from_this()));
  }

  void OnRead(beast::error_code ec, std::size_t) {
    if (ec) {  // closed by the client, a frame over max_frame_bytes, a broken connection
      Close();
      return;
    }
    const bool text = ws_.got_text();
    std::string message = beast::buffers_to_string(in_.data());
    in_.consume(in_.size());
    Handle(text, message);
    if (!closed_) DoRead();
  }

  void Status(int level, const std::string& message) {
    Json j;
    j["op"] = "status";
    j["level"] = level;
    j["message"] = message;
    Queue(std::make_shared<const std::string>(j.dump()), false);
  }

  void Bad(const std::string& message) {
    ++server_.counters.bad_client_msgs;
    Status(kStatusError, message);
  }

  void Handle(bool text, const std::string& message) {
    if (!text) {
      Bad("binary client messages are not accepted (this server has no clientPublish capability)");
      return;
    }
    if (message.size() > server_.params.max_client_message_bytes) {
      Bad("client message of " + std::to_string(message.size()) + " bytes exceeds the limit of " +
          std::to_string(server_.params.max_client_message_bytes) + " bytes; ignored");
      return;
    }
    const Json j = Json::parse(message, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) {
      Bad("client message is not valid JSON; ignored");
      return;
    }
    if (!j.is_object() || !j.contains("op") || !j["op"].is_string()) {
      Bad("client message is not a JSON object with a string field 'op'; ignored");
      return;
    }
    const std::string op = j["op"].get<std::string>();
    if (op == "subscribe") {
      Subscribe(j);
    } else if (op == "unsubscribe") {
      Unsubscribe(j);
    } else {
      Bad("unsupported op '" + op.substr(0, 64) + "' (this server takes subscribe, unsubscribe)");
    }
  }

  void Subscribe(const Json& j) {
    if (!j.contains("subscriptions") || !j["subscriptions"].is_array()) {
      Bad("subscribe: 'subscriptions' must be an array");
      return;
    }
    bool added = false;
    for (const Json& s : j["subscriptions"]) {
      if (!s.is_object() || !s.contains("id") || !s["id"].is_number_unsigned() ||
          !s.contains("channelId") || !s["channelId"].is_number_integer()) {
        Bad("subscribe: each subscription needs an unsigned 'id' and an integer 'channelId'");
        continue;
      }
      const auto id_wide = s["id"].get<std::uint64_t>();
      const auto channel = s["channelId"].get<long long>();
      if (id_wide > UINT32_MAX) {
        Bad("subscribe: subscription id " + std::to_string(id_wide) + " does not fit 32 bits");
        continue;
      }
      if (channel < 0 || channel >= static_cast<long long>(server_.channels.size())) {
        Bad("subscribe: no channel " + std::to_string(channel));
        continue;
      }
      const auto id = static_cast<std::uint32_t>(id_wide);
      if (subscriptions_.count(id) != 0) {
        Bad("subscribe: subscription id " + std::to_string(id) + " is already in use");
        continue;
      }
      bool twice = false;
      for (const auto& [other, sub] : subscriptions_) twice = twice || sub.channel == channel;
      if (twice) {
        Bad("subscribe: already subscribed to channel " + std::to_string(channel));
        continue;
      }
      subscriptions_[id] = Subscription{static_cast<int>(channel), 0};
      ++server_.hub.subscribers[channel];
      added = true;
    }
    // What the new subscriptions have now (the kept obstacles and mission,
    // the latest state, the run's history) goes out at once, in this
    // handler, not at the next pump.
    if (added) Pump(Clock::now());
  }

  void Unsubscribe(const Json& j) {
    if (!j.contains("subscriptionIds") || !j["subscriptionIds"].is_array()) {
      Bad("unsubscribe: 'subscriptionIds' must be an array");
      return;
    }
    for (const Json& s : j["subscriptionIds"]) {
      if (!s.is_number_unsigned() || s.get<std::uint64_t>() > UINT32_MAX) {
        Bad("unsubscribe: subscription ids are unsigned 32-bit numbers");
        continue;
      }
      auto it = subscriptions_.find(static_cast<std::uint32_t>(s.get<std::uint64_t>()));
      if (it == subscriptions_.end()) {
        Status(kStatusWarning, "unsubscribe: no subscription " + s.dump());
        continue;
      }
      --server_.hub.subscribers[it->second.channel];
      subscriptions_.erase(it);
    }
  }

  void Queue(std::shared_ptr<const std::string> data, bool binary,
             std::shared_ptr<const std::string> payload = nullptr) {
    if (closed_) return;
    Out out{std::move(data), binary, std::move(payload)};
    queued_bytes_ += out.Size();
    out_.push_back(std::move(out));
    if (!writing_) DoWrite();
  }

  void DoWrite() {
    writing_ = true;
    const Out& out = out_.front();
    ws_.binary(out.binary);
    const std::array<asio::const_buffer, 2> buffers{
        asio::buffer(*out.data), out.payload ? asio::buffer(*out.payload) : asio::const_buffer()};
    ws_.async_write(buffers, beast::bind_front_handler(&WsSession::OnWrite, shared_from_this()));
  }

  void OnWrite(beast::error_code ec, std::size_t) {
    writing_ = false;
    if (closed_) return;
    if (ec) {
      Close();
      return;
    }
    queued_bytes_ -= out_.front().Size();
    out_.pop_front();
    if (!out_.empty()) DoWrite();
  }

  Server::Impl& server_;
  websocket::stream<beast::tcp_stream> ws_;
  http::request<http::string_body> req_;
  beast::flat_buffer in_;
  std::deque<Out> out_;
  std::size_t queued_bytes_ = 0;
  bool writing_ = false;
  bool closed_ = false;
  bool registered_ = false;
  Clock::time_point over_since_{};
  std::uint64_t sent_time_ns_ = 0;
  std::uint64_t timeline_ = 0;  ///< hub.timeline when last looked at
  std::map<std::uint32_t, Subscription> subscriptions_;
  std::vector<Slot> scratch_;
};

// One plain HTTP connection: static files, or the upgrade to a WsSession.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(Server::Impl& server, tcp::socket&& socket)
      : server_(server), stream_(std::move(socket)) {}

  void Run() { DoRead(); }

 private:
  void DoRead() {
    parser_.emplace();
    parser_->header_limit(16 * 1024);
    parser_->body_limit(16 * 1024);
    stream_.expires_after(std::chrono::seconds(15));
    http::async_read(stream_, buffer_, *parser_,
                     beast::bind_front_handler(&HttpSession::OnRead, shared_from_this()));
  }

  void OnRead(beast::error_code ec, std::size_t) {
    if (ec) {  // end of stream, timeout, or a request over the limits: just close
      beast::error_code ignored;
      stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
      return;
    }
    http::request<http::string_body> req = parser_->release();
    if (websocket::is_upgrade(req)) {
      const auto offered = req[http::field::sec_websocket_protocol];
      if (!OffersSubprotocol(std::string_view(offered.data(), offered.size()))) {
        ++server_.counters.clients_refused;
        Respond(req, http::status::bad_request, "text/plain",
                "this server speaks the Foxglove WebSocket protocol: request the subprotocol " +
                    std::string(kSubprotocol) + "\n",
                false);
        return;
      }
      if (server_.counters.clients_now >= server_.params.max_clients) {
        ++server_.counters.clients_refused;
        Respond(req, http::status::service_unavailable, "text/plain",
                "too many clients (" + std::to_string(server_.params.max_clients) + ")\n", false);
        return;
      }
      std::make_shared<WsSession>(server_, stream_.release_socket())->Run(std::move(req));
      return;
    }
    ++server_.counters.http_requests;
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      Respond(req, http::status::method_not_allowed, "text/plain", "GET only\n", req.keep_alive());
      return;
    }
    std::string_view target(req.target().data(), req.target().size());
    target = target.substr(0, target.find('?'));
    for (const StaticFile& f : server_.files) {
      if (f.path == target) {
        Respond(req, http::status::ok, f.content_type, std::string(f.body), req.keep_alive());
        return;
      }
    }
    Respond(req, http::status::not_found, "text/plain", "not found\n", req.keep_alive());
  }

  void Respond(const http::request<http::string_body>& req, http::status status,
               const std::string& type, std::string body, bool keep_alive) {
    auto res = std::make_shared<http::response<http::string_body>>(status, req.version());
    res->set(http::field::server, "formation_spy serve");
    res->set(http::field::content_type, type);
    res->set(http::field::cache_control, "no-store");
    res->keep_alive(keep_alive);
    const bool head = req.method() == http::verb::head;
    res->body() = std::move(body);
    res->prepare_payload();
    if (head) res->body().clear();
    response_ = res;
    http::async_write(stream_, *res,
                      [self = shared_from_this(), keep_alive](beast::error_code ec, std::size_t) {
                        self->response_.reset();
                        if (!ec && keep_alive) {
                          self->DoRead();
                        } else {
                          beast::error_code ignored;
                          self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
                        }
                      });
  }

  Server::Impl& server_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::shared_ptr<http::response<http::string_body>> response_;
};

void Server::Impl::DoAccept() {
  acceptor->async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted || !acceptor->is_open()) return;
    if (!ec) std::make_shared<HttpSession>(*this, std::move(socket))->Run();
    DoAccept();
  });
}

void Server::Impl::SchedulePump() {
  pump_timer->expires_after(std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(params.pump_period_s)));
  pump_timer->async_wait([this](beast::error_code ec) {
    if (ec) return;
    Pump();
    SchedulePump();
  });
}

void Server::Impl::Pump() {
  const Clock::time_point now = Clock::now();
  const std::vector<std::shared_ptr<WsSession>> all = sessions;  // Pump may unregister
  for (const auto& s : all) s->Pump(now);
}

void Server::Impl::Unregister(const WsSession* s) {
  for (auto it = sessions.begin(); it != sessions.end(); ++it) {
    if (it->get() == s) {
      sessions.erase(it);
      return;
    }
  }
}

Server::Server(ServerParams params, std::vector<ChannelSpec> channels,
               std::vector<StaticFile> files)
    : impl_(std::make_unique<Impl>(std::move(params), std::move(channels), std::move(files))) {
  Json info;
  info["op"] = "serverInfo";
  info["name"] = impl_->params.name;
  info["capabilities"] = Json::array({"time"});
  info["supportedEncodings"] = Json::array();
  info["metadata"] = Json::object();
  info["sessionId"] = std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(
                                         std::chrono::system_clock::now().time_since_epoch())
                                         .count());
  impl_->server_info = info.dump();
  Json adv;
  adv["op"] = "advertise";
  adv["channels"] = Json::array();
  for (std::size_t i = 0; i < impl_->channels.size(); ++i) {
    const ChannelSpec& c = impl_->channels[i];
    Json ch;
    ch["id"] = i;
    ch["topic"] = c.topic;
    ch["encoding"] = "json";
    ch["schemaName"] = c.schema_name;
    ch["schema"] = c.schema;
    ch["schemaEncoding"] = "jsonschema";
    adv["channels"].push_back(ch);
  }
  impl_->advertise = adv.dump();
}

Server::~Server() {
  Stop();
}

void Server::Start() {
  Impl& m = *impl_;
  beast::error_code ec;
  const asio::ip::address address = asio::ip::make_address(m.params.bind, ec);
  if (ec) throw std::runtime_error("--bind '" + m.params.bind + "': not an IP address");
  const tcp::endpoint endpoint(address, static_cast<unsigned short>(m.params.port));
  m.acceptor.emplace(m.ioc);
  auto fail = [&](const char* what) {
    throw std::runtime_error(std::string("cannot listen on ") + m.params.bind + ":" +
                             std::to_string(m.params.port) + " (" + what + "): " + ec.message());
  };
  if (m.acceptor->open(endpoint.protocol(), ec)) fail("open");
  if (m.acceptor->set_option(asio::socket_base::reuse_address(true), ec)) fail("reuse_address");
  if (m.acceptor->bind(endpoint, ec)) fail("bind");
  if (m.acceptor->listen(asio::socket_base::max_listen_connections, ec)) fail("listen");
  m.bound_port = m.acceptor->local_endpoint().port();
  m.pump_timer.emplace(m.ioc);
  m.DoAccept();
  m.SchedulePump();
  m.thread = std::thread([&m] { m.ioc.run(); });
}

void Server::Stop() {
  Impl& m = *impl_;
  if (!m.thread.joinable()) return;
  asio::post(m.ioc, [&m] {
    beast::error_code ec;
    if (m.acceptor) m.acceptor->close(ec);
    if (m.pump_timer) m.pump_timer->cancel();
    const auto all = m.sessions;
    for (const auto& s : all) s->Close();
    m.ioc.stop();
  });
  m.thread.join();
  m.sessions.clear();
}

int Server::port() const {
  return impl_->bound_port;
}

void Server::Publish(int channel, long long key, std::uint64_t time_ns, std::string payload) {
  Hub& hub = impl_->hub;
  auto data = std::make_shared<const std::string>(std::move(payload));
  std::lock_guard lock(hub.mutex);
  Slot& slot = hub.slots.at(static_cast<std::size_t>(channel))[key];
  slot.seq = ++hub.seq;
  slot.time_ns = time_ns;
  slot.payload = std::move(data);
}

bool Server::HasSubscribers(int channel) const {
  return impl_->hub.subscribers[channel].load() > 0;
}

void Server::SetTime(std::uint64_t time_ns) {
  Hub& hub = impl_->hub;
  if (hub.time_ns.exchange(time_ns) > time_ns) ++hub.timeline;
}

ServerStats Server::Stats() const {
  const Counters& c = impl_->counters;
  ServerStats s;
  s.clients_now = c.clients_now;
  s.clients_total = c.clients_total;
  s.clients_refused = c.clients_refused;
  s.clients_dropped = c.clients_dropped;
  s.messages_sent = c.messages_sent;
  s.skipped_pumps = c.skipped_pumps;
  s.bad_client_msgs = c.bad_client_msgs;
  s.http_requests = c.http_requests;
  s.behind_channel = c.behind_channel;
  return s;
}

}  // namespace formation::spy::foxglove
