// The MPU6050 register file against the InvenSense register map (rev 4.2) as docs/brat.md states it.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstdint>

#include "sim/devices/mpu6050_registers.hpp"

namespace {

using gaitlab::sim::Mpu6050Registers;

constexpr uint8_t kSmplrtDiv = 0x19;
constexpr uint8_t kConfig = 0x1A;
constexpr uint8_t kGyroConfig = 0x1B;
constexpr uint8_t kAccelConfig = 0x1C;
constexpr uint8_t kAccelXoutH = 0x3B;
constexpr uint8_t kTempOutH = 0x41;
constexpr uint8_t kGyroXoutH = 0x43;
constexpr uint8_t kPwrMgmt1 = 0x6B;
constexpr uint8_t kWhoAmI = 0x75;

uint8_t read_reg(Mpu6050Registers& mpu, uint8_t reg) {
  uint8_t v = 0xAA;
  mpu.read(reg, &v, 1);
  return v;
}

void write_reg(Mpu6050Registers& mpu, uint8_t reg, uint8_t value) { mpu.write(reg, &value, 1); }

int16_t read_int16(Mpu6050Registers& mpu, uint8_t reg) {
  uint8_t b[2] = {};
  mpu.read(reg, b, 2);
  return static_cast<int16_t>(static_cast<uint16_t>((b[0] << 8) | b[1]));
}

Mpu6050Registers awake() {
  Mpu6050Registers mpu;
  write_reg(mpu, kPwrMgmt1, 0x00);
  return mpu;
}

}  // namespace

TEST_CASE("power-on registers hold their reset values and WHO_AM_I is 0x68", "[mpu6050]") {
  Mpu6050Registers mpu;
  CHECK(read_reg(mpu, kWhoAmI) == 0x68);
  CHECK(read_reg(mpu, kPwrMgmt1) == 0x40);
  CHECK(read_reg(mpu, kSmplrtDiv) == 0x00);
  CHECK(read_reg(mpu, kConfig) == 0x00);
  CHECK(read_reg(mpu, kGyroConfig) == 0x00);
  CHECK(read_reg(mpu, kAccelConfig) == 0x00);
  std::array<uint8_t, 14> data{};
  data.fill(0xAA);
  mpu.read(kAccelXoutH, data.data(), data.size());
  for (uint8_t b : data) CHECK(b == 0);
  CHECK(mpu.asleep());
  CHECK(mpu.accel_lsb_per_g() == 16384);
}

TEST_CASE("asleep at power-on the data registers do not update", "[mpu6050]") {
  Mpu6050Registers mpu;
  mpu.set_sample({0.0, 0.0, 1.0}, {10.0, 0.0, 0.0}, 25.0);
  CHECK(read_int16(mpu, kAccelXoutH + 4) == 0);
  CHECK(read_int16(mpu, kGyroXoutH) == 0);

  write_reg(mpu, kPwrMgmt1, 0x00);
  CHECK_FALSE(mpu.asleep());
  mpu.set_sample({0.0, 0.0, 1.0}, {10.0, 0.0, 0.0}, 25.0);
  CHECK(read_int16(mpu, kAccelXoutH + 4) == 16384);

  // Back to sleep: the last values stay.
  write_reg(mpu, kPwrMgmt1, 0x40);
  mpu.set_sample({0.0, 0.0, -1.0}, {0.0, 0.0, 0.0}, 25.0);
  CHECK(read_int16(mpu, kAccelXoutH + 4) == 16384);
  CHECK(read_int16(mpu, kGyroXoutH) == 1310);
}

TEST_CASE("DEVICE_RESET restores the power-on state and clears itself", "[mpu6050]") {
  Mpu6050Registers mpu = awake();
  write_reg(mpu, kAccelConfig, 0x18);
  write_reg(mpu, kSmplrtDiv, 0x04);
  mpu.set_sample({0.5, 0.0, 0.0}, {0.0, 0.0, 0.0}, 30.0);
  REQUIRE(read_int16(mpu, kAccelXoutH) != 0);

  write_reg(mpu, kPwrMgmt1, 0x80);
  CHECK(read_reg(mpu, kPwrMgmt1) == 0x40);
  CHECK(read_reg(mpu, kAccelConfig) == 0x00);
  CHECK(read_reg(mpu, kSmplrtDiv) == 0x00);
  CHECK(read_int16(mpu, kAccelXoutH) == 0);
  CHECK(read_reg(mpu, kWhoAmI) == 0x68);
  CHECK(mpu.asleep());
}

TEST_CASE("AFS_SEL in ACCEL_CONFIG bits 4:3 scales the accelerometer", "[mpu6050]") {
  const std::array<int, 4> lsb_per_g = {16384, 8192, 4096, 2048};
  for (uint8_t afs = 0; afs < 4; ++afs) {
    Mpu6050Registers mpu = awake();
    write_reg(mpu, kAccelConfig, static_cast<uint8_t>(afs << 3));
    CHECK(mpu.accel_lsb_per_g() == lsb_per_g[afs]);
    mpu.set_sample({0.5, -0.25, 1.0}, {0.0, 0.0, 0.0}, 25.0);
    CHECK(read_int16(mpu, kAccelXoutH) == lsb_per_g[afs] / 2);
    CHECK(read_int16(mpu, kAccelXoutH + 2) == -lsb_per_g[afs] / 4);
    CHECK(read_int16(mpu, kAccelXoutH + 4) == lsb_per_g[afs]);
  }
}

TEST_CASE("FS_SEL in GYRO_CONFIG bits 4:3 scales the gyro at 131, 65.5, 32.8 and 16.4 LSB per deg/s",
          "[mpu6050]") {
  const std::array<double, 4> lsb_per_dps = {131.0, 65.5, 32.8, 16.4};
  for (uint8_t fs = 0; fs < 4; ++fs) {
    Mpu6050Registers mpu = awake();
    write_reg(mpu, kGyroConfig, static_cast<uint8_t>(fs << 3));
    CHECK(mpu.gyro_lsb_per_dps() == lsb_per_dps[fs]);
    mpu.set_sample({0.0, 0.0, 0.0}, {100.0, -50.0, 10.0}, 25.0);
    CHECK(read_int16(mpu, kGyroXoutH) == std::lround(100.0 * lsb_per_dps[fs]));
    CHECK(read_int16(mpu, kGyroXoutH + 2) == std::lround(-50.0 * lsb_per_dps[fs]));
    CHECK(read_int16(mpu, kGyroXoutH + 4) == std::lround(10.0 * lsb_per_dps[fs]));
  }
}

TEST_CASE("sample registers are big-endian int16 and saturate at +32767 and -32768", "[mpu6050]") {
  Mpu6050Registers mpu = awake();
  mpu.set_sample({1.0, 3.0, -3.0}, {0.0, 0.0, 0.0}, 25.0);
  uint8_t x[2] = {};
  mpu.read(kAccelXoutH, x, 2);
  CHECK(x[0] == 0x40);  // 16384 = 0x4000, high byte first
  CHECK(x[1] == 0x00);
  CHECK(read_int16(mpu, kAccelXoutH + 2) == 32767);
  CHECK(read_int16(mpu, kAccelXoutH + 4) == -32768);

  mpu.set_sample({-1.0 / 16384.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, 25.0);
  mpu.read(kAccelXoutH, x, 2);
  CHECK(x[0] == 0xFF);  // -1 in two's complement
  CHECK(x[1] == 0xFF);
}

TEST_CASE("temperature raw is (temp_c - 36.53) * 340", "[mpu6050]") {
  Mpu6050Registers mpu = awake();
  mpu.set_sample({0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, 36.53);
  CHECK(read_int16(mpu, kTempOutH) == 0);
  mpu.set_sample({0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, 25.0);
  const int16_t raw = read_int16(mpu, kTempOutH);
  CHECK(raw == std::lround((25.0 - 36.53) * 340.0));
  CHECK(raw / 340.0 + 36.53 == Approx(25.0).margin(1.0 / 340.0));
}

TEST_CASE("a burst read from ACCEL_XOUT_H auto-increments across the 14 data bytes", "[mpu6050]") {
  Mpu6050Registers mpu = awake();
  mpu.set_sample({0.1, 0.2, 0.3}, {1.0, 2.0, 3.0}, 40.0);
  std::array<uint8_t, 14> burst{};
  mpu.read(kAccelXoutH, burst.data(), burst.size());
  for (uint8_t i = 0; i < 14; ++i) CHECK(burst[i] == read_reg(mpu, static_cast<uint8_t>(kAccelXoutH + i)));
  const auto word = [&](size_t i) {
    return static_cast<int16_t>(static_cast<uint16_t>((burst[2 * i] << 8) | burst[2 * i + 1]));
  };
  CHECK(word(0) == std::lround(0.1 * 16384));
  CHECK(word(2) == std::lround(0.3 * 16384));
  CHECK(word(3) == std::lround((40.0 - 36.53) * 340.0));
  CHECK(word(4) == 131);
  CHECK(word(6) == 393);
}

TEST_CASE("a burst write auto-increments and brat-node's start-up sequence lands", "[mpu6050]") {
  Mpu6050Registers mpu;
  const uint8_t config[] = {0x04, 0x03, 0x08, 0x10};  // SMPLRT_DIV, CONFIG, GYRO_CONFIG, ACCEL_CONFIG
  mpu.write(kSmplrtDiv, config, sizeof(config));
  CHECK(read_reg(mpu, kSmplrtDiv) == 0x04);
  CHECK(read_reg(mpu, kConfig) == 0x03);
  CHECK(read_reg(mpu, kGyroConfig) == 0x08);
  CHECK(read_reg(mpu, kAccelConfig) == 0x10);
  CHECK(mpu.accel_lsb_per_g() == 4096);
  CHECK(mpu.gyro_lsb_per_dps() == 65.5);
}

TEST_CASE("writes to WHO_AM_I and the data registers are ignored", "[mpu6050]") {
  Mpu6050Registers mpu = awake();
  write_reg(mpu, kWhoAmI, 0x12);
  CHECK(read_reg(mpu, kWhoAmI) == 0x68);
  const uint8_t junk[14] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14};
  mpu.write(kAccelXoutH, junk, sizeof(junk));
  std::array<uint8_t, 14> data{};
  mpu.read(kAccelXoutH, data.data(), data.size());
  for (uint8_t b : data) CHECK(b == 0);
}
