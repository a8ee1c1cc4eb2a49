#include "firmware/pi/byte_link.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace gaitlab::pi {
namespace detail {
bool set_custom_baud(int fd, int baud);  // tty_baud.cpp
}  // namespace detail

namespace {

speed_t standard_speed(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    default: return 0;
  }
}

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

int open_raw_tty(const std::string& path, int baud) {
  const std::string what = "serial port '" + path + "' at " + std::to_string(baud) + " baud";
  if (baud <= 0) throw std::runtime_error(what + ": the baud rate must be positive");
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open " + what + ": " + std::strerror(errno));
  termios tio{};
  if (tcgetattr(fd, &tio) != 0) {
    const std::string err = std::strerror(errno);
    ::close(fd);
    throw std::runtime_error(what + " is not a tty: " + err);
  }
  cfmakeraw(&tio);
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS | CSIZE);
  tio.c_cflag |= CS8 | CLOCAL | CREAD;
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  const speed_t speed = standard_speed(baud);
  if (speed != 0) {
    cfsetispeed(&tio, speed);
    cfsetospeed(&tio, speed);
  }
  bool ok = tcsetattr(fd, TCSANOW, &tio) == 0;
  if (ok && speed == 0) ok = detail::set_custom_baud(fd, baud);
  if (!ok) {
    const std::string err = std::strerror(errno);
    ::close(fd);
    throw std::runtime_error("cannot configure " + what + ": " + err);
  }
  tcflush(fd, TCIOFLUSH);
  return fd;
}

TtyByteLink::TtyByteLink(const std::string& path, int baud) : fd_(open_raw_tty(path, baud)) {}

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
