// The real brat-node binary against in-test devices: a FakeSsc32 on a pty (the controller's serial
// port), an MPU6050 register file on the I2C socket, and a host over TCP.
#include <catch2/catch.hpp>

#include <pty.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <vector>

#include "common/frame.hpp"
#include "firmware/pi/byte_link.hpp"
#include "firmware/pi/fakes/fake_ssc32.hpp"
#include "firmware/pi/host_link.hpp"
#include "firmware/pi/ssc32_driver.hpp"
#include "tests/pi/live_rig.hpp"

using namespace gaitlab;
using namespace gaitlab::test::pi_rig;
using namespace std::chrono_literals;

TEST_CASE("the tty link talks to an SSC-32 on a pty", "[pi][tty]") {
  PtySsc32 controller;
  pi::TtyByteLink link(controller.port(), 115200);
  pi::Ssc32Driver driver(link, 500ms);
  std::string version;
  REQUIRE(driver.version(version) == pi::Ssc32Status::Ok);
  CHECK(version == pi::FakeSsc32::kVersion);
  REQUIRE(driver.move({{0, 1700}}, 0) == pi::Ssc32Status::Ok);
  std::vector<int> pulses;
  REQUIRE(driver.read_pulses({0}, pulses) == pi::Ssc32Status::Ok);
  CHECK(pulses == std::vector<int>{1700});
}

TEST_CASE("reading from an SSC-32 port whose other end has closed returns by the deadline", "[pi][tty]") {
  // brat-node stopping after the emulator (or a USB adapter) went away: it asks the controller for
  // positions to hold, and must get "no reply", not spin in the read for ever.
  int master = -1;
  int slave = -1;
  REQUIRE(::openpty(&master, &slave, nullptr, nullptr, nullptr) == 0);
  const std::string path = ::ttyname(slave);
  pi::TtyByteLink link(path, 115200);
  ::close(slave);
  ::close(master);
  uint8_t buf[4];
  const auto start = std::chrono::steady_clock::now();
  CHECK(link.read(buf, sizeof buf, start + 200ms) == 0);
  CHECK(std::chrono::steady_clock::now() - start < 2s);
  pi::Ssc32Driver driver(link, 100ms);
  std::vector<int> pulses;
  CHECK(driver.read_pulses({0}, pulses) != pi::Ssc32Status::Ok);
}

TEST_CASE("the host serial link opens a pty at 250000 baud and notices its hang-up", "[pi][tty]") {
  int master = -1, slave = -1;
  char name[256] = {};
  REQUIRE(::openpty(&master, &slave, name, nullptr, nullptr) == 0);
  {
    pi::SerialHostLink link(name, 250000);
    const uint8_t hello[3] = {1, 0, 2};
    link.write(hello, sizeof hello);
    uint8_t got[3] = {};
    size_t n = 0;
    const auto deadline = std::chrono::steady_clock::now() + 2s;
    while (n < 3 && std::chrono::steady_clock::now() < deadline) {
      pollfd p{master, POLLIN, 0};
      if (::poll(&p, 1, 10) > 0) n += static_cast<size_t>(std::max<ssize_t>(0, ::read(master, got + n, 3 - n)));
    }
    REQUIRE(n == 3);
    CHECK(got[2] == 2);

    // The other end goes away: the link notices the hang-up instead of spinning on it.
    ::close(master);
    master = -1;
    uint8_t buf[8];
    const auto hangup_deadline = std::chrono::steady_clock::now() + 2s;
    while (link.connected() && std::chrono::steady_clock::now() < hangup_deadline) {
      CHECK(link.read(buf, sizeof buf) == 0);
    }
    CHECK_FALSE(link.connected());
  }
  ::close(slave);
}

TEST_CASE("brat-node serves a host over TCP with the SSC-32 on a pty and the MPU6050 on a socket",
          "[pi][binary]") {
  PtySsc32 controller;
  SocketMpu mpu("/tmp/gaitlab-test-pi-live-" + std::to_string(::getpid()) + ".sock");
  test::ChildProcess node({test::bin("brat-node"), "--ssc32", controller.port(), "--i2c",
                           "unix:" + mpu.path(), "--listen", "tcp://127.0.0.1:0"});
  const std::string marker = "host link on tcp://127.0.0.1:";
  REQUIRE(wait_stderr(node, marker, 5s));
  const std::string err = node.err();
  const uint16_t port = static_cast<uint16_t>(std::stoi(err.substr(err.find(marker) + marker.size())));
  CHECK(err.find("SSC32-V2.50USB") != std::string::npos);
  CHECK(err.find("MPU6050 on unix:" + mpu.path() + " ready") != std::string::npos);

  Host host(gaitlab::test::connect_loopback(port));
  host.send(proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, 99u, 0, {}});
  proto::Capabilities caps{};
  REQUIRE(host.receive(caps, 5s));
  CHECK(caps.nonce_echo == 99u);
  CHECK(caps.robot == proto::RobotKind::Brat);
  CHECK(caps.joint_count == 6);

  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::AbsoluteMicros;
  cmd.duration_ms = 20;
  cmd.count = 6;
  const int16_t targets[6] = {1600, 1500, 1500, 1400, 1500, 1500};
  for (int i = 0; i < 6; ++i) cmd.targets[i] = targets[i];
  host.send(cmd);
  proto::SensorSample sample{};
  REQUIRE(host.receive(sample, 5s));
  CHECK(controller.saw_line("#16P1600#17P1500#18P1500#2P1600#1P1500#0P1500T20\r"));
  CHECK(sample.positions[0] == 1600);
  CHECK(sample.positions[3] == 1400);
  CHECK(sample.accel_raw[2] == 16384);

  // The host goes away: the watchdog fires and the pose is held, not released.
  host.close();
  REQUIRE(wait_stderr(node, "link timeout", 5s));
  CHECK(controller.wait_line("#16P1600#17P1500#18P1500#2P1600#1P1500#0P1500T0\r", 2s));

  node.signal(SIGTERM);
  const auto code = node.wait_exit(5s);
  REQUIRE(code.has_value());
  CHECK(*code == 0);
}
