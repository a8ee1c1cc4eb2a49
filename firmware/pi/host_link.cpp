#include "firmware/pi/host_link.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "firmware/pi/byte_link.hpp"

namespace gaitlab::pi {

// --- shared ----------------------------------------------------------------------------------------

void HostLink::queue(const uint8_t* data, size_t len) {
  pending_.insert(pending_.end(), data, data + len);
  if (pending_.size() > kMaxPendingTx) {
    pending_.erase(pending_.begin(), pending_.end() - static_cast<std::ptrdiff_t>(kMaxPendingTx));
  }
}

bool HostLink::flush_pending(int fd) {
  while (!pending_.empty()) {
    const ssize_t n = ::send(fd, pending_.data(), pending_.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      pending_.erase(pending_.begin(), pending_.begin() + n);
      continue;
    }
    if (n < 0 && errno == ENOTSOCK) {
      // A tty: send() is for sockets only.
      const ssize_t w = ::write(fd, pending_.data(), pending_.size());
      if (w > 0) {
        pending_.erase(pending_.begin(), pending_.begin() + w);
        continue;
      }
      return w < 0 && (errno == EAGAIN || errno == EINTR);
    }
    return n < 0 && (errno == EAGAIN || errno == EINTR);
  }
  return true;
}

// --- serial ----------------------------------------------------------------------------------------

SerialHostLink::SerialHostLink(const std::string& path, int baud, LogSink log)
    : path_(path), baud_(baud), fd_(open_raw_tty(path, baud)), log_(std::move(log)) {}

SerialHostLink::~SerialHostLink() {
  if (fd_ >= 0) ::close(fd_);
}

void SerialHostLink::add_poll_fds(std::vector<pollfd>& fds) const {
  if (fd_ < 0) return;
  fds.push_back({fd_, static_cast<short>(POLLIN | (pending_.empty() ? 0 : POLLOUT)), 0});
}

void SerialHostLink::reopen_if_due() {
  const auto now = std::chrono::steady_clock::now();
  if (now < next_reopen_) return;
  next_reopen_ = now + kReopenInterval;
  try {
    fd_ = open_raw_tty(path_, baud_);
  } catch (const std::runtime_error&) {
    fd_ = -1;
  }
}

size_t SerialHostLink::read(uint8_t* buf, size_t cap) {
  if (fd_ < 0) reopen_if_due();
  if (fd_ < 0) return 0;
  const ssize_t n = ::read(fd_, buf, cap);
  if (n > 0) {
    if (hangup_reported_ && log_) log_("host link " + describe() + " is back");
    hangup_reported_ = false;
    return static_cast<size_t>(n);
  }
  // A raw tty with VMIN 0 reads 0 both when it is idle and when it hung up; POLLHUP tells them
  // apart (a hung-up port polls ready forever, which would make the main loop spin).
  pollfd p{fd_, POLLIN, 0};
  const bool hung_up = (n < 0 && errno == EIO) ||
                       (::poll(&p, 1, 0) > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0);
  if (hung_up) {
    // USB gadget unplugged, pty closed: close it and try again once a second. The node's
    // watchdog holds the pose meanwhile.
    ::close(fd_);
    fd_ = -1;
    pending_.clear();
    next_reopen_ = std::chrono::steady_clock::now() + kReopenInterval;
    // Reported once: a port nobody has opened on the other side may hang up at every reopen.
    if (!hangup_reported_ && log_) log_("host link " + describe() + " hung up");
    hangup_reported_ = true;
  }
  return 0;
}

void SerialHostLink::write(const uint8_t* data, size_t len) {
  if (fd_ < 0) return;
  queue(data, len);
  // A write that fails drops nothing but time: a read notices a hung-up port.
  (void)flush_pending(fd_);
}

std::string SerialHostLink::describe() const { return path_ + " at " + std::to_string(baud_) + " baud"; }

// --- TCP -------------------------------------------------------------------------------------------

ListenAddress parse_listen_url(const std::string& url) {
  const std::string prefix = "tcp://";
  const std::string what = "--listen '" + url + "'";
  if (url.compare(0, prefix.size(), prefix) != 0) {
    throw std::invalid_argument(what + ": expected tcp://HOST:PORT");
  }
  const std::string rest = url.substr(prefix.size());
  const size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= rest.size()) {
    throw std::invalid_argument(what + ": expected tcp://HOST:PORT");
  }
  ListenAddress a;
  a.host = rest.substr(0, colon);
  const std::string port = rest.substr(colon + 1);
  if (port.find_first_not_of("0123456789") != std::string::npos || port.size() > 5 ||
      std::stoi(port) > 65535) {
    throw std::invalid_argument(what + ": port '" + port + "' is not in 0..65535");
  }
  a.port = static_cast<uint16_t>(std::stoi(port));
  return a;
}

TcpHostLink::TcpHostLink(const ListenAddress& address, LogSink log)
    : host_(address.host), log_(std::move(log)) {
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
      ::listen(listen_fd_, 4) != 0) {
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
  if (client_fd_ >= 0) ::close(client_fd_);
  if (listen_fd_ >= 0) ::close(listen_fd_);
}

void TcpHostLink::add_poll_fds(std::vector<pollfd>& fds) const {
  fds.push_back({listen_fd_, POLLIN, 0});
  if (client_fd_ >= 0) {
    fds.push_back({client_fd_, static_cast<short>(POLLIN | (pending_.empty() ? 0 : POLLOUT)), 0});
  }
}

void TcpHostLink::drop_client(const std::string& why) {
  if (client_fd_ < 0) return;
  ::close(client_fd_);
  client_fd_ = -1;
  pending_.clear();
  if (log_) log_("host disconnected: " + why);
}

void TcpHostLink::accept_waiting() {
  for (;;) {
    sockaddr_in peer{};
    socklen_t len = sizeof peer;
    const int fd = ::accept4(listen_fd_, reinterpret_cast<sockaddr*>(&peer), &len,
                             SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) return;
    // A host reconnecting means the old connection is dead even if TCP has not noticed yet.
    if (client_fd_ >= 0) drop_client("replaced by a new connection");
    const int one = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    client_fd_ = fd;
    char addr[INET_ADDRSTRLEN] = {};
    inet_ntop(AF_INET, &peer.sin_addr, addr, sizeof addr);
    if (log_) log_(std::string("host connected from ") + addr + ":" + std::to_string(ntohs(peer.sin_port)));
  }
}

size_t TcpHostLink::read(uint8_t* buf, size_t cap) {
  accept_waiting();
  if (client_fd_ < 0) return 0;
  const ssize_t n = ::recv(client_fd_, buf, cap, MSG_DONTWAIT);
  if (n > 0) return static_cast<size_t>(n);
  if (n == 0) {
    drop_client("closed by the host");
  } else if (errno != EAGAIN && errno != EINTR) {
    drop_client(std::strerror(errno));
  }
  return 0;
}

void TcpHostLink::write(const uint8_t* data, size_t len) {
  if (client_fd_ < 0) return;  // nobody to hear it: heartbeats to no one are not worth keeping
  queue(data, len);
  if (!flush_pending(client_fd_)) drop_client(std::strerror(errno));
}

std::string TcpHostLink::describe() const { return "tcp://" + host_ + ":" + std::to_string(port_); }

}  // namespace gaitlab::pi
