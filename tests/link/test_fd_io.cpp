// What a read() of nothing means on each kind of descriptor: a tty whose input was flushed away is
// still there; a tty whose other side hung up, or a socket whose peer closed, is gone.
#include <fcntl.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "host/link/fd_io.hpp"
#include "host/link/robot.hpp"
#include "raw_pty.hpp"

using gaitlab::host::detail::fd_read_some;
using gaitlab::host::detail::zero_read_means_gone;

TEST_CASE("a tty whose waiting input was flushed reads as nothing, not as a vanished port", "[link][fd]") {
  gaitlab::test::RawPty pty;
  termios tio{};
  REQUIRE(tcgetattr(pty.slave, &tio) == 0);
  tio.c_cc[VMIN] = 0;  // as hostd sets its port (common/posix/serial_tty.cpp)
  tio.c_cc[VTIME] = 0;
  REQUIRE(tcsetattr(pty.slave, TCSANOW, &tio) == 0);
  const uint8_t bytes[3] = {1, 2, 3};
  REQUIRE(::write(pty.master, bytes, sizeof bytes) == 3);
  uint8_t buf[8];
  REQUIRE(fd_read_some(pty.slave, buf, sizeof buf, std::chrono::milliseconds(1000), "pty") == 3);
  // What the read finds after poll() said POLLIN and the queue was flushed in between: nothing.
  REQUIRE(::read(pty.slave, buf, sizeof buf) == 0);
  CHECK_FALSE(zero_read_means_gone(pty.slave));
  CHECK(fd_read_some(pty.slave, buf, sizeof buf, std::chrono::milliseconds(0), "pty") == 0);
}

TEST_CASE("a tty whose other side hung up is gone", "[link][fd]") {
  gaitlab::test::RawPty pty;
  ::close(pty.master);
  pty.master = ::open("/dev/null", O_RDONLY);  // the fixture closes something of its own
  CHECK(zero_read_means_gone(pty.slave));
  uint8_t buf[8];
  CHECK_THROWS_AS(fd_read_some(pty.slave, buf, sizeof buf, std::chrono::milliseconds(1000), "pty"),
                  gaitlab::host::LinkError);
}

TEST_CASE("a socket whose peer closed is gone", "[link][fd]") {
  int sv[2];
  REQUIRE(::socketpair(AF_UNIX, SOCK_STREAM, 0, sv) == 0);
  ::close(sv[1]);
  CHECK(zero_read_means_gone(sv[0]));
  uint8_t buf[8];
  CHECK_THROWS_WITH(fd_read_some(sv[0], buf, sizeof buf, std::chrono::milliseconds(1000), "tcp"),
                    Catch::Contains("port gone (end of file)"));
  ::close(sv[0]);
}
