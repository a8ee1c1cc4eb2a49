#include <catch2/catch.hpp>

#include <vector>

#include "firmware/mega/adxl345.hpp"
#include "firmware/mega/board_pins.hpp"
#include "firmware/mega/twi_master.hpp"
#include "tests/mega/fake_twi.hpp"

namespace mega = gaitlab::mega;
using mega::TwiResult;

namespace {

using gaitlab::mega::test::FakeTwi;

void load_sample(FakeTwi& bus, int16_t x, int16_t y, int16_t z) {
  const int16_t v[3] = {x, y, z};
  for (int i = 0; i < 3; ++i) {
    bus.regs[0x32 + 2 * i] = static_cast<uint8_t>(v[i] & 0xFF);
    bus.regs[0x33 + 2 * i] = static_cast<uint8_t>((static_cast<uint16_t>(v[i]) >> 8) & 0xFF);
  }
}

}  // namespace

TEST_CASE("twi register write reaches the slave and ends with a stop", "[mega][twi]") {
  FakeTwi bus;
  mega::TwiMaster twi(bus);
  twi.begin();
  REQUIRE(twi.write_reg(mega::kAdxl345Address, 0x2D, 0x08) == TwiResult::Ok);
  REQUIRE(bus.writes.size() == 1);
  REQUIRE(bus.writes[0] == std::make_pair(uint8_t{0x2D}, uint8_t{0x08}));
  REQUIRE(bus.stops == 1);
  REQUIRE(twi.errors() == 0);
}

TEST_CASE("twi burst read uses a repeated start and returns consecutive registers", "[mega][twi]") {
  FakeTwi bus;
  for (int i = 0; i < 64; ++i) bus.regs[i] = static_cast<uint8_t>(0x40 + i);
  mega::TwiMaster twi(bus);
  twi.begin();
  uint8_t buf[6] = {};
  REQUIRE(twi.read_regs(mega::kAdxl345Address, 0x32, buf, 6) == TwiResult::Ok);
  for (int i = 0; i < 6; ++i) REQUIRE(buf[i] == 0x40 + 0x32 + i);
  REQUIRE(bus.starts == 2);
  REQUIRE(bus.stops == 1);
}

TEST_CASE("a missing slave nacks its address and the transfer fails with a stop", "[mega][twi]") {
  FakeTwi bus;
  bus.slave_present = false;
  mega::TwiMaster twi(bus);
  twi.begin();
  uint8_t b = 0x77;
  REQUIRE(twi.read_regs(mega::kAdxl345Address, 0x00, &b, 1) == TwiResult::AddressNack);
  REQUIRE(b == 0x77);
  REQUIRE(bus.stops == 1);
  REQUIRE(twi.errors() == 1);
  REQUIRE(twi.write_reg(mega::kAdxl345Address, 0x2D, 0) == TwiResult::AddressNack);
  REQUIRE(twi.errors() == 2);
}

TEST_CASE("a dead bus times out instead of hanging and resets the peripheral", "[mega][twi]") {
  FakeTwi bus;
  bus.dead_bus = true;
  mega::TwiMaster twi(bus);
  twi.begin();
  uint8_t buf[6];
  REQUIRE(twi.read_regs(mega::kAdxl345Address, 0x32, buf, 6) == TwiResult::Timeout);
  REQUIRE(bus.resets == 1);
  // Bounded by one phase timeout (fake clock: 3 us per look).
  REQUIRE(bus.now_us <= mega::TwiMaster::kPhaseTimeoutUs + 20);
  // The bus comes back: the next transfer works.
  bus.dead_bus = false;
  bus.regs[0] = 0xE5;
  REQUIRE(twi.read_regs(mega::kAdxl345Address, 0x00, buf, 1) == TwiResult::Ok);
  REQUIRE(buf[0] == 0xE5);
}

TEST_CASE("adxl345 init checks devid and sets full resolution 16 g, 100 hz, measure", "[mega][adxl]") {
  FakeTwi bus;
  bus.regs[0x00] = 0xE5;
  mega::TwiMaster twi(bus);
  twi.begin();
  mega::Adxl345 accel(twi, mega::kAdxl345Address);
  REQUIRE(accel.init() == mega::AccelStatus::Ok);
  REQUIRE(bus.regs[0x31] == 0x0B);  // FULL_RES | range +-16 g
  REQUIRE(bus.regs[0x2C] == 0x0A);  // 100 Hz
  REQUIRE(bus.regs[0x2D] == 0x08);  // measure
  REQUIRE(bus.writes.back().first == 0x2D);  // measure mode last, after configuring in standby
  REQUIRE(mega::adxl345::kLsbPerG == 256);
}

TEST_CASE("adxl345 burst read decodes little-endian signed axes", "[mega][adxl]") {
  FakeTwi bus;
  bus.regs[0x00] = 0xE5;
  mega::TwiMaster twi(bus);
  twi.begin();
  mega::Adxl345 accel(twi, mega::kAdxl345Address);
  REQUIRE(accel.init() == mega::AccelStatus::Ok);
  load_sample(bus, 256, -3, -4095);
  int16_t raw[3] = {};
  REQUIRE(accel.read(raw));
  REQUIRE(raw[0] == 256);
  REQUIRE(raw[1] == -3);
  REQUIRE(raw[2] == -4095);
}

TEST_CASE("a wrong device id is a sensor failure, not garbage samples", "[mega][adxl]") {
  FakeTwi bus;
  bus.regs[0x00] = 0x68;  // an MPU6050 answering at the same address would read like this
  load_sample(bus, 1, 2, 3);
  mega::TwiMaster twi(bus);
  twi.begin();
  mega::Adxl345 accel(twi, mega::kAdxl345Address);
  REQUIRE(accel.init() == mega::AccelStatus::WrongDevid);
  REQUIRE(accel.last_devid() == 0x68);
  REQUIRE(bus.writes.empty());
  int16_t raw[3] = {7, 7, 7};
  REQUIRE_FALSE(accel.read(raw));
  REQUIRE(raw[0] == 7);
}

TEST_CASE("a missing adxl345 reports no answer and reads fail", "[mega][adxl]") {
  FakeTwi bus;
  bus.slave_present = false;
  mega::TwiMaster twi(bus);
  twi.begin();
  mega::Adxl345 accel(twi, mega::kAdxl345Address);
  REQUIRE(accel.init() == mega::AccelStatus::NoAnswer);
  int16_t raw[3];
  REQUIRE_FALSE(accel.read(raw));
  // The sensor appears later (plugged in): a second init succeeds.
  bus.slave_present = true;
  bus.regs[0x00] = 0xE5;
  REQUIRE(accel.init() == mega::AccelStatus::Ok);
  REQUIRE(accel.read(raw));
}

TEST_CASE("an acked address reported as a data ack (simavr 1.6) still counts as an ack", "[mega][twi]") {
  FakeTwi bus;
  bus.simavr16_sla_w_status = true;
  bus.regs[0x00] = 0xE5;
  mega::TwiMaster twi(bus);
  twi.begin();
  mega::Adxl345 accel(twi, mega::kAdxl345Address);
  REQUIRE(accel.init() == mega::AccelStatus::Ok);
  REQUIRE(bus.regs[0x2D] == 0x08);
  REQUIRE(twi.errors() == 0);
}
