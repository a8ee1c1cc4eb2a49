#pragma once
// A pty pair whose slave is raw from the start, so nothing a fake or real board writes on the master
// side is echoed back or translated before the host's transport opens the slave by name.
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <string>

namespace gaitlab::test {

struct RawPty {
  int master = -1;
  int slave = -1;
  std::string name;
  RawPty() {
    char buf[128];
    REQUIRE(openpty(&master, &slave, buf, nullptr, nullptr) == 0);
    name = buf;
    termios tio{};
    REQUIRE(tcgetattr(slave, &tio) == 0);
    cfmakeraw(&tio);
    REQUIRE(tcsetattr(slave, TCSANOW, &tio) == 0);
  }
  ~RawPty() {
    ::close(master);
    ::close(slave);
  }
  RawPty(const RawPty&) = delete;
  RawPty& operator=(const RawPty&) = delete;
};

}  // namespace gaitlab::test
