#include "host/link/fd_io.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "host/link/robot.hpp"

namespace gaitlab::host::detail {
namespace {

[[noreturn]] void fail(const std::string& what, const char* action, int err) {
  throw LinkError(what + ": " + action + " failed: " + std::strerror(err));
}

}  // namespace

bool zero_read_means_gone(int fd) {
  if (!::isatty(fd)) return true;
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, 0) > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0;
}

size_t fd_read_some(int fd, uint8_t* buf, size_t cap, std::chrono::milliseconds timeout,
                    const std::string& what) {
  pollfd p{fd, POLLIN, 0};
  const int timeout_ms = static_cast<int>(timeout.count() < 0 ? 0 : timeout.count());
  const int r = ::poll(&p, 1, timeout_ms);
  if (r < 0) {
    if (errno == EINTR) return 0;
    fail(what, "poll", errno);
  }
  if (r == 0) return 0;
  if (p.revents & POLLNVAL) throw LinkError(what + ": port closed");
  if (!(p.revents & POLLIN) && (p.revents & (POLLHUP | POLLERR)))
    throw LinkError(what + ": port gone (hang-up)");
  const ssize_t n = ::read(fd, buf, cap);
  if (n > 0) return static_cast<size_t>(n);
  if (n == 0) {
    if (zero_read_means_gone(fd)) throw LinkError(what + ": port gone (end of file)");
    return 0;
  }
  if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return 0;
  if (errno == EIO) throw LinkError(what + ": port gone (" + std::strerror(errno) + ")");
  fail(what, "read", errno);
}

void fd_write_all(int fd, FdKind kind, const uint8_t* data, size_t len, const std::string& what) {
  size_t done = 0;
  while (done < len) {
    // MSG_NOSIGNAL: a peer that closed the socket must become a LinkError, not a SIGPIPE.
    const ssize_t n = kind == FdKind::Socket ? ::send(fd, data + done, len - done, MSG_NOSIGNAL)
                                             : ::write(fd, data + done, len - done);
    if (n > 0) {
      done += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      // The descriptor is non-blocking (Asio opens it so); wait for room, but not forever: a
      // wedged USB adapter must not hang the caller.
      pollfd p{fd, POLLOUT, 0};
      const int r = ::poll(&p, 1, 1000);
      if (r == 0) throw LinkError(what + ": write timed out (output buffer full for 1 s)");
      if (r < 0 && errno != EINTR) fail(what, "poll", errno);
      if (r > 0 && !(p.revents & POLLOUT)) throw LinkError(what + ": port gone (hang-up)");
      continue;
    }
    fail(what, "write", n < 0 ? errno : EIO);
  }
}

}  // namespace gaitlab::host::detail
