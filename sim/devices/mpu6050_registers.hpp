#pragma once
// The MPU6050 as an I2C register file (docs/brat.md "The MPU6050"): reset values, sleep, ranges,
// big-endian sample registers with auto-increment. The emulator writes the physics into it with
// set_sample(); brat-node reads it over the I2C socket (i2c_socket_server.hpp) exactly as over
// i2c-dev on the Pi.
#include <array>
#include <cstddef>
#include <cstdint>

#include "sim/devices/i2c_socket_server.hpp"

namespace gaitlab::sim {

class Mpu6050Registers : public I2cDevice {
 public:
  static constexpr uint8_t kAddress = 0x68;

  Mpu6050Registers();  // power-on state: asleep (PWR_MGMT_1 = 0x40), ranges +-2 g / 250 dps

  // One I2C transaction addressed to this device, the register pointer first.
  void write(uint8_t reg, const uint8_t* data, size_t len) override;
  void read(uint8_t reg, uint8_t* out, size_t len) override;

  // Physics in: specific force in g, angular rate in deg/s, temperature in C. Ignored while asleep
  // (the data registers keep their last values), converted with the current ranges otherwise.
  void set_sample(const std::array<double, 3>& accel_g, const std::array<double, 3>& gyro_dps, double temp_c);

  bool asleep() const;
  int accel_lsb_per_g() const;      // 16384 / 8192 / 4096 / 2048 by AFS_SEL
  double gyro_lsb_per_dps() const;  // 131 / 65.5 / 32.8 / 16.4 by FS_SEL

 private:
  void reset();  // power-on values, also what DEVICE_RESET restores
  void put_int16(uint8_t reg, int16_t value);  // big-endian, high byte at reg

  std::array<uint8_t, 128> regs_{};
};

}  // namespace gaitlab::sim
