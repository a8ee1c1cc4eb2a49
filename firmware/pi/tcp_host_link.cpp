#include "firmware/pi/tcp_host_link.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

#include "common/hmac_sha256.hpp"

namespace gaitlab::pi {
namespace {

// A refused or replaced connection gets this long to read its NACK and close its end; closing at
// once with its bytes unread would reset the connection and could destroy the NACK on the way.
constexpr uint64_t kDrainMs = 1000;

uint64_t steady_ms() {
  return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                   std::chrono::steady_clock::now().time_since_epoch())
                                   .count());
}

}  // namespace

struct TcpHostLink::Connection {
  int fd = -1;
  std::string peer;  // "A.B.C.D:PORT", for log lines
  uint32_t addr = 0;  // IPv4, host byte order (what NACK InUse reports)
  uint16_t peer_port = 0;
  uint32_t challenge = 0;
  proto::FrameReceiver rx;
  // The wire bytes of the frame being received: a valid one is handed to the node exactly as sent.
  std::vector<uint8_t> raw;
  proto::FrameWriter tx;  // the link's own frames to a connection that is not the owner
  std::vector<uint8_t> pending;
  uint64_t last_valid_ms = 0;
  uint32_t dropped = 0;
  bool closing = false;  // refused or replaced: flush, shut down our side, wait for the peer's close
  bool shut_down = false;
  uint64_t close_deadline_ms = 0;
  bool dead = false;
};

TcpHostLink::TcpHostLink(const ListenAddress& address, LogSink log, TcpLinkOptions options)
    : host_(address.host), log_(std::move(log)), options_(std::move(options)) {
  if (!options_.clock_ms) options_.clock_ms = steady_ms;
  if (!options_.secret.empty() && !options_.random32) {
    urandom_fd_ = ::open("/dev/urandom", O_RDONLY | O_CLOEXEC);
    if (urandom_fd_ < 0) throw std::runtime_error(std::string("cannot open /dev/urandom: ") + std::strerror(errno));
    options_.random32 = [fd = urandom_fd_]() {
      uint32_t v = 0;
      if (::read(fd, &v, sizeof v) != static_cast<ssize_t>(sizeof v)) {
        throw std::runtime_error(std::string("cannot read /dev/urandom: ") + std::strerror(errno));
      }
      return v;
    };
  }
  const std::string what = "tcp://" + address.host + ":" + std::to_string(address.port);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(address.port);
  if (inet_pton(AF_INET, address.host.c_str(), &sa.sin_addr) != 1) {
    addrinfo hints{};
    hints.ai_family = AF_INET;
    addrinfo* res = nullptr;
    if (getaddrinfo(address.host.c_str(), nullptr, &hints, &res) != 0 || res == nullptr) {
      throw std::runtime_error("cannot listen on " + what + ": unknown host '" + address.host + "'");
    }
    sa.sin_addr = reinterpret_cast<sockaddr_in*>(res->ai_addr)->sin_addr;
    freeaddrinfo(res);
  }
  listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (listen_fd_ < 0) throw std::runtime_error("cannot listen on " + what + ": " + std::strerror(errno));
  const int one = 1;
  setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&sa), sizeof sa) != 0 ||
      ::listen(listen_fd_, static_cast<int>(kMaxConnections)) != 0) {
    const std::string err = std::strerror(errno);
    ::close(listen_fd_);
    throw std::runtime_error("cannot listen on " + what + ": " + err);
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  port_ = ntohs(bound.sin_port);
}

TcpHostLink::~TcpHostLink() {
  for (const auto& c : conns_) {
    if (c->fd >= 0) ::close(c->fd);
  }
  if (listen_fd_ >= 0) ::close(listen_fd_);
  if (urandom_fd_ >= 0) ::close(urandom_fd_);
}

std::string TcpHostLink::describe() const { return "tcp://" + host_ + ":" + std::to_string(port_); }

uint32_t TcpHostLink::challenge() const {
  return owner_ != nullptr && !options_.secret.empty() ? owner_->challenge : 0;
}

void TcpHostLink::add_poll_fds(std::vector<pollfd>& fds) const {
  fds.push_back({listen_fd_, POLLIN, 0});
  for (const auto& c : conns_) {
    if (c->dead) continue;
    fds.push_back({c->fd, static_cast<short>(POLLIN | (c->pending.empty() ? 0 : POLLOUT)), 0});
  }
}

size_t TcpHostLink::read(uint8_t* buf, size_t cap) {
  // One service per main-loop pass: the frames it finds reach the node in one Node::poll(), and
  // the node's answers (written after that poll) go to the connection that owned them.
  if (!pass_open_) {
    service();
    pass_open_ = true;
  }
  if (to_node_.empty()) {
    pass_open_ = false;
    return 0;
  }
  const size_t n = std::min(cap, to_node_.size());
  std::copy(to_node_.begin(), to_node_.begin() + static_cast<std::ptrdiff_t>(n), buf);
  to_node_.erase(to_node_.begin(), to_node_.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

void TcpHostLink::write(const uint8_t* data, size_t len) {
  watch_node_output(data, len);
  if (owner_ == nullptr) return;  // nobody to hear it: heartbeats to no one are not worth keeping
  queue(owner_->pending, data, len);
  if (!flush_pending(owner_->fd, owner_->pending)) {
    const std::string err = std::strerror(errno);
    close_now(*owner_, "host disconnected: " + owner_->peer + ": " + err);
    reap();
  }
}

void TcpHostLink::service() {
  const uint64_t now = options_.clock_ms();
  accept_waiting(now);
  for (const auto& cp : conns_) {
    Connection& c = *cp;
    if (c.dead) continue;
    receive(c, now);
    if (c.dead) continue;
    if (c.closing) {
      finish_close_if_flushed(c);
      if (now >= c.close_deadline_ms) close_now(c, "");
      continue;
    }
    if (&c != owner_ && now - c.last_valid_ms >= kIdleCloseMs) {
      close_now(c, "closing " + c.peer + ": no valid frame for " + std::to_string(now - c.last_valid_ms) +
                   " ms (" + std::to_string(c.dropped) + " frames dropped)");
      continue;
    }
    if (!c.pending.empty() && !flush_pending(c.fd, c.pending)) {
      close_now(c, "host disconnected: " + c.peer + ": " + std::strerror(errno));
    }
  }
  reap();
}

void TcpHostLink::accept_waiting(uint64_t now_ms) {
  for (;;) {
    sockaddr_in peer{};
    socklen_t len = sizeof peer;
    const int fd = ::accept4(listen_fd_, reinterpret_cast<sockaddr*>(&peer), &len,
                             SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) return;
    if (conns_.size() >= kMaxConnections) {
      // The oldest connection that does not own the session makes room: a client that connects
      // over and over cannot lock the owner's successor out.
      for (const auto& c : conns_) {
        if (c.get() == owner_) continue;
        close_now(*c, "closing " + c->peer + " to make room for a new connection");
        break;
      }
      reap();
    }
    const int one = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    auto c = std::make_unique<Connection>();
    c->fd = fd;
    c->addr = ntohl(peer.sin_addr.s_addr);
    c->peer_port = ntohs(peer.sin_port);
    char addr[INET_ADDRSTRLEN] = {};
    inet_ntop(AF_INET, &peer.sin_addr, addr, sizeof addr);
    c->peer = std::string(addr) + ":" + std::to_string(c->peer_port);
    c->last_valid_ms = now_ms;
    if (!options_.secret.empty()) {
      // Zero means "no secret" on the wire (docs/protocol.md), so it is never a challenge.
      do {
        c->challenge = options_.random32();
      } while (c->challenge == 0);
    }
    if (log_) log_("host connected from " + c->peer);
    // The challenge at once: a host need not wait for the node's next HEARTBEAT to answer it.
    send_heartbeat(*c);
    conns_.push_back(std::move(c));
  }
}

void TcpHostLink::receive(Connection& c, uint64_t now_ms) {
  uint8_t buf[512];
  size_t budget = kReadBudget;
  while (budget > 0 && !c.dead) {
    const ssize_t n = ::recv(c.fd, buf, std::min(sizeof buf, budget), MSG_DONTWAIT);
    if (n == 0) {
      close_now(c, c.closing ? "" : "host disconnected: " + c.peer + " closed the connection");
      return;
    }
    if (n < 0) {
      if (errno != EAGAIN && errno != EINTR) {
        close_now(c, c.closing ? "" : "host disconnected: " + c.peer + ": " + std::strerror(errno));
      }
      return;
    }
    budget -= static_cast<size_t>(n);
    if (c.closing) continue;  // its NACK is on the way; what it says now is not read
    for (ssize_t i = 0; i < n && !c.closing && !c.dead; ++i) {
      const uint8_t b = buf[i];
      // An overlong frame never completes (the receiver drops it whole), so its bytes need no room.
      if (c.raw.size() < proto::kMaxWireFrame) c.raw.push_back(b);
      const bool complete = c.rx.push(b);
      if (b != proto::kDelimiter) continue;
      if (complete) on_frame(c, c.rx.frame(), now_ms);
      c.raw.clear();
    }
  }
}

void TcpHostLink::on_frame(Connection& c, const proto::Frame& frame, uint64_t now_ms) {
  c.last_valid_ms = now_ms;
  if (frame.header.type == proto::MsgType::Hello) {
    on_hello(c, frame);
  } else if (&c == owner_) {
    forward(c);
  } else {
    ++c.dropped;
    ++dropped_frames_;
  }
}

bool TcpHostLink::auth_ok(const Connection& c, const proto::Frame& frame, std::string& why) const {
  proto::Hello hello{};
  // A HELLO of another protocol version cannot carry auth; the node refuses it by its version
  // without starting a session, so it may pass (and its sender learns what the board runs).
  if (options_.secret.empty() || frame.header.version != proto::kProtocolVersion ||
      !proto::decode_frame(frame, hello)) {
    return true;
  }
  uint8_t want[proto::kHelloAuthSize];
  hello_auth(reinterpret_cast<const uint8_t*>(options_.secret.data()), options_.secret.size(),
             c.challenge, hello.nonce, want);
  uint8_t diff = 0;
  uint8_t any = 0;
  for (uint8_t i = 0; i < proto::kHelloAuthSize; ++i) {
    diff = static_cast<uint8_t>(diff | (want[i] ^ hello.auth[i]));
    any = static_cast<uint8_t>(any | hello.auth[i]);
  }
  if (diff == 0) return true;
  why = any == 0 ? "no auth, and this board has a secret" : "wrong auth";
  return false;
}

void TcpHostLink::on_hello(Connection& c, const proto::Frame& frame) {
  std::string why;
  if (!auth_ok(c, frame, why)) {
    if (log_) log_("refused HELLO from " + c.peer + ": " + why);
    refuse(c, frame, proto::Status::Unauthorized);
    return;
  }
  if (&c == owner_) {
    forward(c);
    node_in_session_ = true;
    return;
  }
  proto::Hello hello{};
  const bool take_over = proto::decode_frame(frame, hello) && (hello.flags & proto::kHelloTakeOver) != 0;
  if (owner_ != nullptr && node_in_session_ && !take_over) {
    if (log_) log_("refused HELLO from " + c.peer + ": the robot is in use by " + owner_->peer);
    refuse(c, frame, proto::Status::InUse);
    return;
  }
  if (owner_ != nullptr) {
    Connection& old = *owner_;
    // The old owner's frames of this pass belong to the session that ends here.
    to_node_.clear();
    begin_close(old, node_in_session_ ? "session of " + old.peer + " taken over by " + c.peer
                                : c.peer + " replaces " + old.peer + ", whose session had ended");
  } else if (log_) {
    log_(c.peer + " owns the session");
  }
  owner_ = &c;
  forward(c);
  node_in_session_ = true;
}

void TcpHostLink::refuse(Connection& c, const proto::Frame& frame, proto::Status status) {
  proto::Nack nack{};
  nack.ref_seq = frame.header.seq;
  nack.ref_type = proto::MsgType::Hello;
  nack.status = status;
  nack.board_version = proto::kProtocolVersion;
  nack.host_version = frame.header.version;
  nack.board_schema = proto::kSchemaHash;
  proto::Hello hello{};
  nack.host_schema = proto::decode_frame(frame, hello) ? hello.schema_hash : 0;
  if (status == proto::Status::InUse && owner_ != nullptr) {
    nack.owner_addr = owner_->addr;
    nack.owner_port = owner_->peer_port;
  }
  send_own(c, nack);
  // The owner keeps its connection (and the node its session): a HELLO it got wrong changes
  // nothing. Anyone else has nothing more to say here.
  if (&c != owner_) begin_close(c, "");
}

void TcpHostLink::forward(const Connection& c) { to_node_.insert(to_node_.end(), c.raw.begin(), c.raw.end()); }

void TcpHostLink::watch_node_output(const uint8_t* data, size_t len) {
  for (size_t i = 0; i < len; ++i) {
    if (!node_output_.push(data[i])) continue;
    proto::Heartbeat hb{};
    if (!proto::decode_frame(node_output_.frame(), hb)) continue;
    last_heartbeat_ = hb;
    // Connections that wait for a session hear the node's pulse too, with their own challenge.
    for (const auto& c : conns_) {
      if (c.get() != owner_ && !c->closing && !c->dead) send_heartbeat(*c);
    }
  }
}

void TcpHostLink::send_heartbeat(Connection& c) {
  proto::Heartbeat hb = last_heartbeat_;
  hb.state = proto::NodeState::NoSession;  // this connection has none
  hb.last_fault = proto::FaultCode::None;
  hb.bad_frames = c.rx.counters().bad_frames();
  hb.rx_overruns = 0;
  hb.challenge = c.challenge;
  send_own(c, hb);
}

template <typename T>
void TcpHostLink::send_own(Connection& c, const T& msg) {
  uint8_t buf[proto::kMaxWireFrame];
  const size_t n = c.tx.write(msg, buf, sizeof buf);
  queue(c.pending, buf, n);
  if (!flush_pending(c.fd, c.pending) && !c.closing) {
    close_now(c, "host disconnected: " + c.peer + ": " + std::strerror(errno));
  }
}

void TcpHostLink::begin_close(Connection& c, const std::string& why) {
  if (!why.empty() && log_) log_(why);
  if (&c == owner_) owner_ = nullptr;
  if (c.closing || c.dead) return;
  c.closing = true;
  c.close_deadline_ms = options_.clock_ms() + kDrainMs;
  finish_close_if_flushed(c);
}

void TcpHostLink::finish_close_if_flushed(Connection& c) {
  if (c.shut_down || c.dead) return;
  if (!flush_pending(c.fd, c.pending)) {
    close_now(c, "");
  } else if (c.pending.empty()) {
    ::shutdown(c.fd, SHUT_WR);
    c.shut_down = true;
  }
}

void TcpHostLink::close_now(Connection& c, const std::string& why) {
  if (!why.empty() && log_) log_(why);
  if (&c == owner_) owner_ = nullptr;
  if (c.dead) return;
  ::close(c.fd);
  c.fd = -1;
  c.dead = true;
}

void TcpHostLink::reap() {
  conns_.erase(std::remove_if(conns_.begin(), conns_.end(), [](const auto& c) { return c->dead; }),
               conns_.end());
}

}  // namespace gaitlab::pi
