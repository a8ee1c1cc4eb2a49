#include "firmware/pi/host_link.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "common/posix/serial_tty.hpp"

namespace gaitlab::pi {

// --- shared ----------------------------------------------------------------------------------------

void HostLink::queue(std::vector<uint8_t>& pending, const uint8_t* data, size_t len) {
  pending.insert(pending.end(), data, data + len);
  if (pending.size() > kMaxPendingTx) {
    pending.erase(pending.begin(), pending.end() - static_cast<std::ptrdiff_t>(kMaxPendingTx));
  }
}

bool HostLink::flush_pending(int fd, std::vector<uint8_t>& pending) {
  while (!pending.empty()) {
    const ssize_t n = ::send(fd, pending.data(), pending.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      pending.erase(pending.begin(), pending.begin() + n);
      continue;
    }
    if (n < 0 && errno == ENOTSOCK) {
      // A tty: send() is for sockets only.
      const ssize_t w = ::write(fd, pending.data(), pending.size());
      if (w > 0) {
        pending.erase(pending.begin(), pending.begin() + w);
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
    : path_(path),
      baud_(baud),
      fd_(posix::open_raw_tty(path, static_cast<uint32_t>(baud))),
      log_(std::move(log)) {}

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
    fd_ = posix::open_raw_tty(path_, static_cast<uint32_t>(baud_));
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
  queue(pending_, data, len);
  // A write that fails drops nothing but time: a read notices a hung-up port.
  (void)flush_pending(fd_, pending_);
}

std::string SerialHostLink::describe() const { return path_ + " at " + std::to_string(baud_) + " baud"; }

// --- TCP address -------------------------------------------------------------------------------------------

ListenAddress parse_listen_url(const std::string& url) {
  const std::string prefix = "tcp://";
  const std::string what = "'" + url + "'";
  if (url.compare(0, prefix.size(), prefix) != 0) {
    throw std::invalid_argument(what + " is not tcp://HOST:PORT");
  }
  const std::string rest = url.substr(prefix.size());
  const size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= rest.size()) {
    throw std::invalid_argument(what + " is not tcp://HOST:PORT");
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

}  // namespace gaitlab::pi
