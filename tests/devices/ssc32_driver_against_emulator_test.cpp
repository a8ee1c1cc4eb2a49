// brat-node's SSC-32 driver against the emulated controller, byte for byte, with every reply fault
// the emulator can inject: a spoiled Q or QP answer must come back as an error status, never as Ok
// and never a hang.
#include <catch2/catch.hpp>

#include <chrono>
#include <string>
#include <vector>

#include "firmware/pi/byte_link.hpp"
#include "firmware/pi/ssc32_driver.hpp"
#include "sim/devices/ssc32_emulator.hpp"
#include "sim/devices/ssc32_memory_link.hpp"

namespace {

using gaitlab::pi::Ssc32Driver;
using gaitlab::pi::Ssc32Status;
using gaitlab::sim::Ssc32Emulator;
using gaitlab::sim::Ssc32ReplyFault;

using EmulatorLink = gaitlab::sim::Ssc32MemoryLink;

constexpr std::chrono::milliseconds kTimeout{5};

}  // namespace

TEST_CASE("the driver reads the emulated controller's honest replies as Ok", "[ssc32][driver]") {
  Ssc32Emulator ssc;
  EmulatorLink link(ssc);
  Ssc32Driver driver(link, kTimeout);
  std::string version;
  CHECK(driver.version(version) == Ssc32Status::Ok);
  CHECK(version == "SSC32-V2.50USB");
  REQUIRE(driver.move({{0, 1500}, {16, 1700}}, 0) == Ssc32Status::Ok);
  bool moving = true;
  CHECK(driver.busy(moving) == Ssc32Status::Ok);
  CHECK_FALSE(moving);
  std::vector<int> pulses;
  CHECK(driver.read_pulses({0, 16, 5}, pulses) == Ssc32Status::Ok);
  CHECK(pulses == std::vector<int>{1500, 1700, 0});
}

TEST_CASE("every reply fault of the emulated controller makes Q, QP and hold fail and clearing it recovers",
          "[ssc32][driver]") {
  const Ssc32ReplyFault fault = GENERATE(Ssc32ReplyFault::Garbled, Ssc32ReplyFault::Short, Ssc32ReplyFault::Extra);
  INFO("fault " << gaitlab::sim::ssc32_reply_fault_name(fault));
  Ssc32Emulator ssc;
  EmulatorLink link(ssc);
  Ssc32Driver driver(link, kTimeout);
  REQUIRE(driver.move({{0, 1500}, {1, 1600}}, 0) == Ssc32Status::Ok);
  ssc.set_reply_fault(fault);

  std::string version;
  const Ssc32Status ver = driver.version(version);
  INFO("VER: " << gaitlab::pi::ssc32_status_name(ver));
  if (fault == Ssc32ReplyFault::Extra) {
    // VER's answer ends at its CR (docs/brat.md): what trails it is dropped before the next command.
    CHECK(ver == Ssc32Status::Ok);
    CHECK(version == "SSC32-V2.50USB");
  } else {
    CHECK(ver != Ssc32Status::Ok);
  }

  bool moving = false;
  const Ssc32Status q = driver.busy(moving);
  INFO("Q: " << gaitlab::pi::ssc32_status_name(q));
  CHECK(q != Ssc32Status::Ok);

  std::vector<int> pulses;
  const Ssc32Status qp = driver.read_pulses({0, 1}, pulses);
  INFO("QP: " << gaitlab::pi::ssc32_status_name(qp));
  CHECK(qp != Ssc32Status::Ok);

  // Moves are not answered, so they still go through; hold needs QP and fails with it.
  CHECK(driver.move({{0, 1400}}, 0) == Ssc32Status::Ok);
  CHECK(ssc.pulse_us(0) == 1400.0);
  CHECK(driver.hold({0, 1}) != Ssc32Status::Ok);

  // Once the line is clean again, the very next query is Ok: no stale junk is taken as a reply.
  ssc.set_reply_fault(Ssc32ReplyFault::None);
  CHECK(driver.busy(moving) == Ssc32Status::Ok);
  CHECK(driver.read_pulses({0, 1}, pulses) == Ssc32Status::Ok);
  CHECK(pulses == std::vector<int>{1400, 1600});
}
