#include <catch2/catch.hpp>

#include <chrono>
#include <string>
#include <vector>

#include "firmware/pi/fakes/fake_ssc32.hpp"
#include "firmware/pi/fakes/scripted_link.hpp"
#include "firmware/pi/ssc32_driver.hpp"

using namespace gaitlab::pi;
using std::chrono::milliseconds;

namespace {

std::string bytes(std::initializer_list<int> values) {
  std::string s;
  for (int v : values) s += static_cast<char>(v);
  return s;
}

}  // namespace

TEST_CASE("a group move is one line with every channel and the time", "[pi][ssc32]") {
  ScriptedLink link;
  Ssc32Driver driver(link);
  REQUIRE(driver.move({{16, 1500}, {2, 1620}, {0, 900}}, 300) == Ssc32Status::Ok);
  REQUIRE(link.lines().size() == 1);
  CHECK(link.lines()[0] == "#16P1500#2P1620#0P900T300\r");
}

TEST_CASE("a group move clamps pulses and refuses channels the controller lacks", "[pi][ssc32]") {
  ScriptedLink link;
  Ssc32Driver driver(link);
  REQUIRE(driver.move({{1, 100}, {3, 9000}}, 0) == Ssc32Status::Ok);
  CHECK(link.lines().back() == "#1P500#3P2500T0\r");
  CHECK(driver.move({{32, 1500}}, 10) == Ssc32Status::BadRequest);
  CHECK(driver.move({}, 10) == Ssc32Status::BadRequest);
  CHECK(link.lines().size() == 1);
}

TEST_CASE("Q answers parse as moving and done", "[pi][ssc32]") {
  ScriptedLink link;
  Ssc32Driver driver(link);
  link.script("+");
  link.script(".");
  bool moving = false;
  REQUIRE(driver.busy(moving) == Ssc32Status::Ok);
  CHECK(moving);
  REQUIRE(driver.busy(moving) == Ssc32Status::Ok);
  CHECK_FALSE(moving);
  CHECK(link.lines() == std::vector<std::string>{"Q\r", "Q\r"});
}

TEST_CASE("QP reads every channel in one line, one byte each times ten", "[pi][ssc32]") {
  ScriptedLink link;
  Ssc32Driver driver(link);
  link.script(bytes({150, 62, 0}));
  std::vector<int> pulses;
  REQUIRE(driver.read_pulses({16, 2, 0}, pulses) == Ssc32Status::Ok);
  CHECK(link.lines().back() == "QP 16 QP 2 QP 0\r");
  CHECK(pulses == std::vector<int>{1500, 620, 0});
}

TEST_CASE("VER returns the version text without its CR", "[pi][ssc32]") {
  ScriptedLink link;
  Ssc32Driver driver(link);
  link.script("SSC32-V2.50USB\r");
  std::string v;
  REQUIRE(driver.version(v) == Ssc32Status::Ok);
  CHECK(v == "SSC32-V2.50USB");
  CHECK(link.lines().back() == "VER\r");
}

TEST_CASE("a silent controller is an error within the timeout, not a hang", "[pi][ssc32]") {
  ScriptedLink link;  // nothing scripted: no reply to anything
  Ssc32Driver driver(link, milliseconds(20));
  bool moving = false;
  std::vector<int> pulses;
  std::string version;
  const auto start = SteadyClock::now();
  CHECK(driver.busy(moving) == Ssc32Status::Timeout);
  CHECK(driver.read_pulses({0, 1}, pulses) == Ssc32Status::Timeout);
  CHECK(driver.version(version) == Ssc32Status::Timeout);
  CHECK(driver.hold({0, 1}) == Ssc32Status::Timeout);
  const auto elapsed = SteadyClock::now() - start;
  CHECK(elapsed >= milliseconds(4 * 20));
  CHECK(elapsed < milliseconds(2000));
}

TEST_CASE("malformed replies are errors", "[pi][ssc32]") {
  ScriptedLink link;
  Ssc32Driver driver(link, milliseconds(10));
  bool moving = false;
  std::vector<int> pulses;
  std::string version;

  SECTION("Q answered by something other than '.' or '+'") {
    link.script("x");
    CHECK(driver.busy(moving) == Ssc32Status::Malformed);
  }
  SECTION("Q answered by a valid status followed by junk") {
    link.script(bytes({'.', 0xFF, 0x00}));
    CHECK(driver.busy(moving) == Ssc32Status::Malformed);
  }
  SECTION("QP answered short") {
    link.script(bytes({150}));
    CHECK(driver.read_pulses({0, 1, 2}, pulses) == Ssc32Status::Timeout);
  }
  SECTION("QP answered long") {
    link.script(bytes({150, 150, 150}));
    CHECK(driver.read_pulses({0, 1}, pulses) == Ssc32Status::Malformed);
  }
  SECTION("QP answered with a pulse outside 500..2500") {
    link.script(bytes({150, 20}));
    CHECK(driver.read_pulses({0, 1}, pulses) == Ssc32Status::Malformed);
  }
  SECTION("VER answered with binary garbage") {
    link.script(bytes({0x01, 0xFF, '\r'}));
    CHECK(driver.version(version) == Ssc32Status::Malformed);
  }
  SECTION("VER answered with an endless line") {
    link.script(std::string(200, 'A'));
    CHECK(driver.version(version) == Ssc32Status::Malformed);
  }
  SECTION("the port refuses the write") {
    link.set_write_fails(true);
    CHECK(driver.move({{0, 1500}}, 0) == Ssc32Status::WriteFailed);
    CHECK(driver.busy(moving) == Ssc32Status::WriteFailed);
  }
}

TEST_CASE("a late reply to an earlier command is not taken as the next answer", "[pi][ssc32]") {
  ScriptedLink link;
  Ssc32Driver driver(link, milliseconds(10));
  link.inject("+");  // the '+' a timed-out Q got too late
  link.script(".");
  bool moving = true;
  REQUIRE(driver.busy(moving) == Ssc32Status::Ok);
  CHECK_FALSE(moving);
}

TEST_CASE("hold commands every driven channel to its read-back pulse", "[pi][ssc32]") {
  FakeSsc32 controller;
  ScriptedLink link([&](const std::string& line) { return controller(line); });
  Ssc32Driver driver(link);
  controller.set_pulse(16, 1730);
  controller.set_pulse(0, 1270);
  REQUIRE(driver.hold({16, 17, 0}) == Ssc32Status::Ok);
  REQUIRE(link.lines().size() == 2);
  CHECK(link.lines()[0] == "QP 16 QP 17 QP 0\r");
  // Channel 17 was never driven: commanding it anything would move it.
  CHECK(link.lines()[1] == "#16P1730#0P1270T0\r");
  CHECK(controller.pulse(16) == 1730);
  CHECK(controller.pulse(17) == 0);
}
