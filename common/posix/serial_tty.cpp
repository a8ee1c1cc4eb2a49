#include "common/posix/serial_tty.hpp"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "common/posix/termios2_baud.hpp"

namespace gaitlab::posix {
namespace {

constexpr std::array<std::pair<uint32_t, speed_t>, 14> kStandardSpeeds{{
    {1200, B1200}, {2400, B2400}, {4800, B4800}, {9600, B9600}, {19200, B19200},
    {38400, B38400}, {57600, B57600}, {115200, B115200}, {230400, B230400}, {460800, B460800},
    {500000, B500000}, {921600, B921600}, {1000000, B1000000}, {2000000, B2000000},
}};

// The Bxxx constant of `baud`, or B0 when it has none.
speed_t standard_speed(uint32_t baud) {
  for (const auto& [rate, speed] : kStandardSpeeds) {
    if (rate == baud) return speed;
  }
  return B0;
}

uint32_t standard_rate(speed_t speed) {
  for (const auto& [rate, s] : kStandardSpeeds) {
    if (s == speed) return rate;
  }
  return 0;
}

}  // namespace

int set_raw_8n1(int fd, uint32_t baud) {
  if (baud == 0) return EINVAL;
  termios tio{};
  if (tcgetattr(fd, &tio) != 0) return errno;
  cfmakeraw(&tio);
  // cfmakeraw leaves software flow control on input: with IXOFF the kernel would put XOFF/XON bytes
  // of its own into our binary frames whenever its buffer fills.
  tio.c_iflag &= ~static_cast<tcflag_t>(IXOFF | IXANY);
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS | CSIZE);
  tio.c_cflag |= CS8 | CLOCAL | CREAD;
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  const speed_t speed = standard_speed(baud);
  if (speed != B0) {
    cfsetispeed(&tio, speed);
    cfsetospeed(&tio, speed);
  }
  if (tcsetattr(fd, TCSANOW, &tio) != 0) return errno;
  if (speed == B0) {
    if (const int err = detail::set_termios2_baud(fd, baud); err != 0) return err;
  }
  if (tcflush(fd, TCIFLUSH) != 0) return errno;
  return 0;
}

uint32_t read_baud(int fd) {
  termios tio{};
  if (tcgetattr(fd, &tio) != 0) return 0;
  // A rate set through BOTHER has no Bxxx constant: only termios2 knows it.
  if (const uint32_t rate = standard_rate(cfgetospeed(&tio)); rate != 0) return rate;
  return detail::termios2_output_baud(fd);
}

int open_raw_tty(const std::string& path, uint32_t baud) {
  const std::string what = "serial port '" + path + "' at " + std::to_string(baud) + " baud";
  if (baud == 0) throw std::runtime_error(what + ": the baud rate must be positive");
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open " + what + ": " + std::strerror(errno));
  if (const int err = set_raw_8n1(fd, baud); err != 0) {
    ::close(fd);
    if (err == ENOTTY) throw std::runtime_error(what + " is not a tty: " + std::strerror(err));
    throw std::runtime_error("cannot configure " + what + ": " + std::strerror(err));
  }
  return fd;
}

}  // namespace gaitlab::posix
