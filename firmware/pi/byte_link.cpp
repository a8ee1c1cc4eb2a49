#include "firmware/pi/byte_link.hpp"

#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>

#include "common/posix/serial_tty.hpp"

namespace gaitlab::pi {
namespace {

int ms_until(SteadyClock::time_point deadline) {
  const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - SteadyClock::now());
  return left.count() < 0 ? 0 : static_cast<int>(left.count());
}

// Waits for `events` on fd until the deadline; true when ready.
bool wait_fd(int fd, short events, SteadyClock::time_point deadline) {
  for (;;) {
    pollfd p{fd, events, 0};
    const int r = ::poll(&p, 1, ms_until(deadline));
    // A hung-up port (the pty's other end closed) is a failure, not a retry, whatever else it
    // reports: a pty slave reports POLLHUP together with POLLIN and then reads nothing.
    if (r > 0) return (p.revents & events) != 0 && (p.revents & (POLLHUP | POLLERR)) == 0;
    if (r == 0) return false;
    if (errno != EINTR) return false;
  }
}

}  // namespace

// A negative rate reaches the helper as 0, which it refuses by name, not as a 4-billion-baud request.
TtyByteLink::TtyByteLink(const std::string& path, int baud)
    : fd_(posix::open_raw_tty(path, static_cast<uint32_t>(baud > 0 ? baud : 0))) {}

TtyByteLink::~TtyByteLink() {
  if (fd_ >= 0) ::close(fd_);
}

bool TtyByteLink::write_all(const uint8_t* data, size_t len, SteadyClock::time_point deadline) {
  size_t done = 0;
  while (done < len) {
    const ssize_t n = ::write(fd_, data + done, len - done);
    if (n > 0) {
      done += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) return false;
    if (!wait_fd(fd_, POLLOUT, deadline)) return false;
  }
  return true;
}

size_t TtyByteLink::read(uint8_t* out, size_t n, SteadyClock::time_point deadline) {
  size_t got = 0;
  while (got < n) {
    const ssize_t r = ::read(fd_, out + got, n - got);
    if (r > 0) {
      got += static_cast<size_t>(r);
      continue;
    }
    // With VMIN = VTIME = 0 an empty port reads 0 like EAGAIN; a hung-up one reads 0 too while poll
    // calls it readable, so the deadline must end the loop, not only poll's timeout.
    if (r < 0 && errno != EAGAIN && errno != EINTR) break;
    if (SteadyClock::now() >= deadline) break;
    if (!wait_fd(fd_, POLLIN, deadline)) break;
  }
  return got;
}

void TtyByteLink::discard_input() {
  tcflush(fd_, TCIFLUSH);
  // A pty (the emulator) may still hold bytes tcflush did not reach: drain what is readable now.
  uint8_t junk[64];
  while (::read(fd_, junk, sizeof junk) > 0) {
  }
}

}  // namespace gaitlab::pi
