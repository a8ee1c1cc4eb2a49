#include "sim/faultlink/relay.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <optional>
#include <stdexcept>

#include "sim/emu/pty_port.hpp"

namespace gaitlab::faultlink {
namespace {

constexpr size_t kChunk = 4096;
// A far end that stops reading loses old bytes rather than growing the relay without bound (a
// board's USB bridge does the same).
constexpr size_t kMaxQueued = 256 * 1024;
// Poll at least this often: the wall clock moves on while nothing arrives.
constexpr int64_t kMaxPollUs = 20000;

std::string errno_text() { return std::strerror(errno); }

void set_nonblocking(int fd) { ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK); }

// Writes what the descriptor takes now, keeps the rest. False when the far end is gone.
bool write_queued(int fd, std::vector<uint8_t>& queue) {
  while (!queue.empty()) {
    const ssize_t n = ::write(fd, queue.data(), queue.size());
    if (n > 0) {
      queue.erase(queue.begin(), queue.begin() + n);
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) break;
    return false;
  }
  if (queue.size() > kMaxQueued) queue.erase(queue.begin(), queue.end() - kMaxQueued);
  return true;
}

addrinfo* resolve(const TcpAddress& a, bool passive) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = passive ? AI_PASSIVE : 0;
  addrinfo* res = nullptr;
  const int rc = ::getaddrinfo(a.host.c_str(), std::to_string(a.port).c_str(), &hints, &res);
  if (rc != 0) throw std::runtime_error("cannot resolve " + a.host + ": " + ::gai_strerror(rc));
  return res;
}

}  // namespace

TcpAddress parse_tcp_url(const std::string& url, bool allow_port_zero) {
  const std::string kScheme = "tcp://";
  const std::string shown = url.substr(0, 80);
  if (url.rfind(kScheme, 0) != 0) throw std::invalid_argument("'" + shown + "' is not tcp://HOST:PORT");
  const std::string rest = url.substr(kScheme.size());
  const size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == rest.size()) {
    throw std::invalid_argument("'" + shown + "' is not tcp://HOST:PORT");
  }
  TcpAddress a;
  a.host = rest.substr(0, colon);
  if (a.host.size() > 2 && a.host.front() == '[' && a.host.back() == ']') a.host = a.host.substr(1, a.host.size() - 2);
  const std::string port_text = rest.substr(colon + 1);
  char* end = nullptr;
  errno = 0;
  const unsigned long port = std::strtoul(port_text.c_str(), &end, 10);
  if (*end != '\0' || errno != 0 || port > 65535 || (port == 0 && !allow_port_zero) ||
      !std::isdigit(static_cast<unsigned char>(port_text[0]))) {
    throw std::invalid_argument("'" + shown + "': '" + port_text.substr(0, 20) + "' is not a TCP port number");
  }
  a.port = static_cast<uint16_t>(port);
  return a;
}

// The node end: a tty opened like hostd opens one, or a TCP connection.
class NodeSide {
 public:
  explicit NodeSide(const std::string& where) : where_(where) {
    if (where.rfind("tcp://", 0) == 0) {
      const TcpAddress a = parse_tcp_url(where, false);
      addrinfo* res = resolve(a, false);
      for (addrinfo* r = res; r && fd_ < 0; r = r->ai_next) {
        fd_ = ::socket(r->ai_family, r->ai_socktype | SOCK_CLOEXEC, r->ai_protocol);
        if (fd_ >= 0 && ::connect(fd_, r->ai_addr, r->ai_addrlen) != 0) {
          ::close(fd_);
          fd_ = -1;
        }
      }
      ::freeaddrinfo(res);
      if (fd_ < 0) throw std::runtime_error("--node " + where + ": cannot connect: " + errno_text());
      const int one = 1;
      ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    } else {
      fd_ = ::open(where.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
      if (fd_ < 0) throw std::runtime_error("--node " + where + ": cannot open: " + errno_text());
      termios tio{};
      if (::tcgetattr(fd_, &tio) != 0) {
        ::close(fd_);
        throw std::runtime_error("--node " + where + ": not a tty (use tcp://HOST:PORT for a socket)");
      }
      ::cfmakeraw(&tio);
      ::tcsetattr(fd_, TCSANOW, &tio);
    }
    set_nonblocking(fd_);
  }
  ~NodeSide() { ::close(fd_); }
  int fd() const { return fd_; }
  const std::string& where() const { return where_; }

  // What arrived (possibly nothing); throws when the node went away.
  size_t read(uint8_t* buf, size_t cap) {
    const ssize_t n = ::read(fd_, buf, cap);
    if (n > 0) return static_cast<size_t>(n);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return 0;
    throw std::runtime_error("--node " + where_ + ": gone (" + (n == 0 ? std::string("end of file") : errno_text()) + ")");
  }
  void write(const std::vector<uint8_t>& bytes) {
    queue_.insert(queue_.end(), bytes.begin(), bytes.end());
    flush();
  }
  void flush() {
    if (!write_queued(fd_, queue_)) throw std::runtime_error("--node " + where_ + ": gone (" + errno_text() + ")");
  }

 private:
  std::string where_;
  int fd_ = -1;
  std::vector<uint8_t> queue_;
};

// The host end: a pty behind a symlink or a TCP listener with one client at a time. Unplugged, it
// is absent: the symlink removed and the pty closed, or the listener and the client closed.
class HostSide {
 public:
  HostSide(const std::string& pty_path, const std::string& listen) : pty_path_(pty_path) {
    if (!listen.empty()) {
      listen_addr_ = parse_tcp_url(listen, true);
      tcp_ = true;
    }
    plug();
  }
  ~HostSide() { unplug(); }

  void plug() {
    if (!tcp_) {
      pty_.emplace(pty_path_);
      return;
    }
    addrinfo* res = resolve(listen_addr_, true);
    int err = 0;
    for (addrinfo* r = res; r && listener_ < 0; r = r->ai_next) {
      listener_ = ::socket(r->ai_family, r->ai_socktype | SOCK_CLOEXEC, r->ai_protocol);
      const int one = 1;
      ::setsockopt(listener_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
      if (listener_ >= 0 && (::bind(listener_, r->ai_addr, r->ai_addrlen) != 0 || ::listen(listener_, 1) != 0)) {
        err = errno;
        ::close(listener_);
        listener_ = -1;
      }
    }
    ::freeaddrinfo(res);
    if (listener_ < 0) {
      throw std::runtime_error("--listen tcp://" + listen_addr_.host + ":" + std::to_string(listen_addr_.port) +
                               ": cannot listen: " + std::strerror(err));
    }
    set_nonblocking(listener_);
    sockaddr_storage bound{};
    socklen_t len = sizeof bound;
    ::getsockname(listener_, reinterpret_cast<sockaddr*>(&bound), &len);
    // A replug listens on the port the first plug got, so the host reconnects to the same address.
    listen_addr_.port = ntohs(bound.ss_family == AF_INET6 ? reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port
                                                         : reinterpret_cast<sockaddr_in*>(&bound)->sin_port);
  }

  void unplug() {
    pty_.reset();
    drop_client();
    if (listener_ >= 0) ::close(listener_);
    listener_ = -1;
  }

  bool present() const { return tcp_ ? listener_ >= 0 : pty_.has_value(); }
  // The descriptors to poll: the data descriptor and, for TCP, the listener.
  int data_fd() const { return tcp_ ? client_ : (pty_ ? pty_->master_fd() : -1); }
  int listener_fd() const { return listener_; }

  // Accepts a waiting client; one at a time, as a serial port has one host.
  std::optional<std::string> accept_client() {
    const int fd = ::accept4(listener_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
    if (fd < 0) return std::nullopt;
    if (client_ >= 0) {
      ::close(fd);
      return std::string("refused");
    }
    client_ = fd;
    const int one = 1;
    ::setsockopt(client_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    return std::string("accepted");
  }

  size_t read(uint8_t* buf, size_t cap) {
    if (!tcp_) return pty_ ? pty_->read(buf, cap) : 0;
    if (client_ < 0) return 0;
    const ssize_t n = ::read(client_, buf, cap);
    if (n > 0) return static_cast<size_t>(n);
    if (n == 0 || (errno != EAGAIN && errno != EINTR)) drop_client();
    return 0;
  }

  void write(const std::vector<uint8_t>& bytes) {
    if (!tcp_) {
      if (pty_ && !bytes.empty()) pty_->write(bytes.data(), bytes.size());
      return;
    }
    if (client_ < 0) return;  // nobody connected: the bytes fall on the floor, as on a bare port
    queue_.insert(queue_.end(), bytes.begin(), bytes.end());
    flush();
  }
  void flush() {
    if (!tcp_) {
      if (pty_) pty_->flush();
    } else if (client_ >= 0 && !write_queued(client_, queue_)) {
      drop_client();
    }
  }

  nlohmann::json describe() const {
    if (tcp_) {
      return {{"listen", address()}, {"port", listen_addr_.port}};
    }
    return {{"path", pty_path_}, {"pty", pty_ ? pty_->slave_name() : ""}};
  }
  std::string address() const {
    if (!tcp_) return pty_path_;
    const bool v6 = listen_addr_.host.find(':') != std::string::npos;
    return "tcp://" + (v6 ? "[" + listen_addr_.host + "]" : listen_addr_.host) + ":" + std::to_string(listen_addr_.port);
  }

 private:
  void drop_client() {
    if (client_ >= 0) ::close(client_);
    client_ = -1;
    queue_.clear();
  }

  std::string pty_path_;
  bool tcp_ = false;
  TcpAddress listen_addr_;
  std::optional<sim::PtyPort> pty_;
  int listener_ = -1;
  int client_ = -1;
  std::vector<uint8_t> queue_;
};

Relay::Relay(RelayOptions options, EventSink events)
    : options_(std::move(options)),
      events_(std::move(events)),
      start_(std::chrono::steady_clock::now()),
      to_node_(options_.schedule, Direction::ToNode, options_.seed),
      to_host_(options_.schedule, Direction::ToHost, options_.seed),
      tap_to_node_(Direction::ToNode, {}),
      tap_to_host_(Direction::ToHost, {}) {
  if (options_.host_pty.empty() == options_.listen.empty()) {
    throw std::invalid_argument("give the host side as exactly one of --pty PATH and --listen tcp://ADDRESS:PORT");
  }
  if (options_.node.empty()) throw std::invalid_argument("--node PATH|tcp://HOST:PORT is required");
  if (!options_.listen.empty()) parse_tcp_url(options_.listen, true);  // a bad URL is exit 2, not 1
  if (!options_.trace_path.empty()) {
    trace_.open(options_.trace_path, std::ios::trunc);
    if (!trace_) throw std::runtime_error("--trace " + options_.trace_path + ": cannot be created");
    auto sink = [this](const nlohmann::json& line) { trace_ << line.dump() << '\n' << std::flush; };
    tap_to_node_ = FrameTap(Direction::ToNode, sink);
    tap_to_host_ = FrameTap(Direction::ToHost, sink);
  }
  node_ = std::make_unique<NodeSide>(options_.node);
  host_ = std::make_unique<HostSide>(options_.host_pty, options_.listen);
  nlohmann::json faults = nlohmann::json::array();
  for (const Fault& f : options_.schedule.faults()) {
    faults.push_back({{"fault", fault_name(f.kind)}, {"value", f.value}, {"dir", scope_name(f.scope)},
                      {"start_s", f.start_us / 1e6},
                      {"for_s", f.duration_us == kForever ? nlohmann::json(nullptr) : nlohmann::json(f.duration_us / 1e6)}});
  }
  nlohmann::json listening = {{"event", "listening"}, {"node", options_.node}, {"seed", options_.seed}, {"faults", faults}};
  listening.update(host_->describe());
  events_(listening);
}

Relay::~Relay() = default;

std::string Relay::host_address() const { return host_->address(); }

int64_t Relay::now_us() const {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - start_).count();
}

void Relay::apply_transitions(int64_t t_us) {
  for (const FaultTransition& tr : options_.schedule.transitions(last_transition_us_, t_us)) {
    const Fault& f = options_.schedule.faults()[tr.index];
    events_({{"event", tr.starts ? "fault_start" : "fault_end"}, {"fault", fault_name(f.kind)}, {"value", f.value},
             {"dir", scope_name(f.scope)}, {"t_s", tr.at_us / 1e6}});
  }
  last_transition_us_ = t_us;
  const bool unplug = options_.schedule.window_end(FaultKind::Unplug, Direction::ToNode, t_us) >= 0;
  if (unplug == unplugged_) return;
  unplugged_ = unplug;
  if (unplug) {
    ++unplugs_;
    host_->unplug();
    events_({{"event", "unplugged"}, {"t_s", t_us / 1e6}});
  } else {
    host_->plug();
    nlohmann::json e = {{"event", "replugged"}, {"t_s", t_us / 1e6}};
    e.update(host_->describe());
    events_(e);
  }
}

void Relay::pump(int64_t t_us) {
  uint8_t buf[kChunk];
  for (size_t n; (n = node_->read(buf, sizeof buf)) > 0;) {
    tap_to_host_.feed(buf, n, t_us);
    to_host_.push(buf, n, t_us);
  }
  for (size_t n; (n = host_->read(buf, sizeof buf)) > 0;) {
    tap_to_node_.feed(buf, n, t_us);
    to_node_.push(buf, n, t_us);
  }
  out_.clear();
  to_node_.release(t_us, out_);
  if (!out_.empty()) node_->write(out_);
  node_->flush();
  out_.clear();
  to_host_.release(t_us, out_);
  host_->write(out_);
  host_->flush();
}

void Relay::run(int stop_fd, const volatile sig_atomic_t* counter_requests) {
  sig_atomic_t requests_seen = counter_requests ? *counter_requests : 0;
  for (;;) {
    int64_t t = now_us();
    apply_transitions(t);
    const int64_t next = std::min({to_node_.next_release_us(), to_host_.next_release_us(),
                                   options_.schedule.next_transition_after(t), t + kMaxPollUs});
    const int timeout_ms = static_cast<int>(std::max<int64_t>(0, (next - t + 999) / 1000));
    pollfd fds[4] = {{stop_fd, POLLIN, 0}, {node_->fd(), POLLIN, 0}, {host_->data_fd(), POLLIN, 0},
                     {host_->listener_fd(), POLLIN, 0}};
    ::poll(fds, 4, timeout_ms);
    if (fds[0].revents & POLLIN) return;
    if (counter_requests && *counter_requests != requests_seen) {
      requests_seen = *counter_requests;
      events_(counters_event());
    }
    if (fds[3].revents & POLLIN) {
      if (auto what = host_->accept_client()) events_({{"event", "client"}, {"action", *what}, {"t_s", now_us() / 1e6}});
    }
    t = now_us();
    apply_transitions(t);
    pump(t);
  }
}

nlohmann::json Relay::counters_event() const {
  auto side = [](const FaultInjector& inj, const FrameTap& tap) {
    const FaultCounters& c = inj.counters();
    return nlohmann::json{{"bytes_in", c.bytes_in},       {"bytes_out", c.bytes_out},   {"dropped", c.dropped},
                          {"flipped", c.flipped},         {"duplicated", c.duplicated}, {"delayed", c.delayed},
                          {"paused", c.paused},           {"unplug_lost", c.unplug_lost},
                          {"held", inj.held()},           {"sent_frames", to_json(tap.counters())}};
  };
  return {{"event", "counters"},
          {"t_s", now_us() / 1e6},
          {"to_node", side(to_node_, tap_to_node_)},
          {"to_host", side(to_host_, tap_to_host_)},
          {"unplugs", unplugs_}};
}

}  // namespace gaitlab::faultlink
