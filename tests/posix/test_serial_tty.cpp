#include <catch2/catch.hpp>

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "common/posix/serial_tty.hpp"
#include "tests/link/raw_pty.hpp"

namespace gaitlab::test {
uint32_t output_baud_of(int fd);  // tests/link/baud_readback.cpp: BOTHER's rate, else 0
}  // namespace gaitlab::test

namespace {

using gaitlab::posix::open_raw_tty;
using gaitlab::posix::read_baud;
using gaitlab::posix::set_raw_8n1;
using gaitlab::test::RawPty;

// A descriptor that closes itself, so a failed CHECK leaks nothing into the next case.
struct Fd {
  int fd;
  explicit Fd(int f) : fd(f) {}
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
};

// Waits for the kernel to move bytes across the pty (it does so on a work queue, not in write()).
bool readable(int fd) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, 5000) == 1 && (p.revents & POLLIN) != 0;
}

std::string message_of(const std::string& path, uint32_t baud) {
  try {
    Fd fd(open_raw_tty(path, baud));
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(opened)";
}

}  // namespace

TEST_CASE("a tty opened at 250000 baud is raw 8N1 and its rate reads back through termios2",
          "[posix][serial]") {
  RawPty pty;
  termios tio{};
  // What a previous user may have left on the line: software flow control, canonical mode, parity.
  REQUIRE(tcgetattr(pty.slave, &tio) == 0);
  tio.c_iflag |= IXON | IXOFF | IXANY | ICRNL;
  tio.c_lflag |= ICANON | ECHO;
  tio.c_cflag |= PARENB | CSTOPB;
  REQUIRE(tcsetattr(pty.slave, TCSANOW, &tio) == 0);
  Fd fd(open_raw_tty(pty.name, 250000));
  REQUIRE(tcgetattr(fd.fd, &tio) == 0);
  CHECK((tio.c_lflag & (ICANON | ECHO | ISIG | IEXTEN)) == 0);
  CHECK((tio.c_iflag & (ICRNL | INLCR | IGNCR | IXON | IXOFF | IXANY | ISTRIP)) == 0);
  CHECK((tio.c_oflag & OPOST) == 0);
  CHECK((tio.c_cflag & CSIZE) == CS8);
  CHECK((tio.c_cflag & (PARENB | CSTOPB | CRTSCTS)) == 0);
  CHECK((tio.c_cflag & (CLOCAL | CREAD)) == (CLOCAL | CREAD));
  CHECK(tio.c_cc[VMIN] == 0);
  CHECK(tio.c_cc[VTIME] == 0);
  CHECK(gaitlab::test::output_baud_of(fd.fd) == 250000u);
  CHECK(read_baud(fd.fd) == 250000u);
  CHECK((::fcntl(fd.fd, F_GETFL) & O_NONBLOCK) != 0);
  CHECK((::fcntl(fd.fd, F_GETFD) & FD_CLOEXEC) != 0);
}

TEST_CASE("a standard rate is set through termios, which qemu-arm translates", "[posix][serial]") {
  RawPty pty;
  Fd fd(open_raw_tty(pty.name, 115200));
  termios tio{};
  REQUIRE(tcgetattr(fd.fd, &tio) == 0);
  CHECK(cfgetospeed(&tio) == B115200);
  CHECK(cfgetispeed(&tio) == B115200);
  CHECK(read_baud(fd.fd) == 115200u);
  // From a non-standard rate back to a standard one: the BOTHER bits do not linger.
  REQUIRE(set_raw_8n1(fd.fd, 250000) == 0);
  REQUIRE(set_raw_8n1(fd.fd, 9600) == 0);
  REQUIRE(tcgetattr(fd.fd, &tio) == 0);
  CHECK(cfgetospeed(&tio) == B9600);
  CHECK(read_baud(fd.fd) == 9600u);
}

TEST_CASE("bytes cross the tty untranslated both ways", "[posix][serial]") {
  RawPty pty;
  Fd fd(open_raw_tty(pty.name, 250000));
  const uint8_t bytes[] = {'\r', '\n', 0x00, 0x03, 0x11, 0xff};  // CR, LF, NUL, ^C, XON
  REQUIRE(::write(pty.master, bytes, sizeof bytes) == static_cast<ssize_t>(sizeof bytes));
  REQUIRE(readable(fd.fd));
  uint8_t got[16] = {};
  REQUIRE(::read(fd.fd, got, sizeof got) == static_cast<ssize_t>(sizeof bytes));
  CHECK(std::equal(bytes, bytes + sizeof bytes, got));

  REQUIRE(::write(fd.fd, bytes, sizeof bytes) == static_cast<ssize_t>(sizeof bytes));
  REQUIRE(readable(pty.master));
  REQUIRE(::read(pty.master, got, sizeof got) == static_cast<ssize_t>(sizeof bytes));
  CHECK(std::equal(bytes, bytes + sizeof bytes, got));
  // Nothing echoed back to the sender, and an empty port reads nothing at once.
  CHECK(::read(fd.fd, got, sizeof got) <= 0);
}

TEST_CASE("input that arrived before the port was opened is discarded", "[posix][serial]") {
  RawPty pty;
  REQUIRE(::write(pty.master, "boot chatter", 12) == 12);
  REQUIRE(readable(pty.slave));  // queued on the line, not still on its way
  Fd fd(open_raw_tty(pty.name, 250000));
  uint8_t got[16];
  const ssize_t n = ::read(fd.fd, got, sizeof got);
  CHECK((n == 0 || (n < 0 && errno == EAGAIN)));
  REQUIRE(::write(pty.master, "x", 1) == 1);
  REQUIRE(readable(fd.fd));
  REQUIRE(::read(fd.fd, got, sizeof got) == 1);
  CHECK(got[0] == 'x');
}

TEST_CASE("a port that cannot be had is refused naming the path, the baud rate and why",
          "[posix][serial]") {
  CHECK(message_of("/nonexistent/ttyX", 115200) ==
        "cannot open serial port '/nonexistent/ttyX' at 115200 baud: No such file or directory");
  CHECK_THAT(message_of("/dev/null", 250000),
             Catch::StartsWith("serial port '/dev/null' at 250000 baud is not a tty"));
  RawPty pty;
  CHECK(message_of(pty.name, 0) == "serial port '" + pty.name + "' at 0 baud: the baud rate must be positive");
}

TEST_CASE("a descriptor that is not a tty is left alone with ENOTTY and reads no rate",
          "[posix][serial]") {
  int p[2];
  REQUIRE(::pipe(p) == 0);
  Fd r(p[0]);
  Fd w(p[1]);
  CHECK(set_raw_8n1(r.fd, 250000) == ENOTTY);
  CHECK(read_baud(r.fd) == 0u);
  RawPty pty;
  CHECK(set_raw_8n1(pty.slave, 0) == EINVAL);
}
