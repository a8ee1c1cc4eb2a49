#pragma once
// An MPU6050-shaped register file on a fake I2C bus: records writes, can NACK everything.
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "firmware/pi/i2c_bus.hpp"
#include "firmware/pi/mpu6050.hpp"

namespace gaitlab::pi {

class FakeI2cBus final : public I2cBus {
 public:
  explicit FakeI2cBus(uint8_t who_am_i = mpu6050::kWhoAmI) {
    regs.fill(0);
    regs[mpu6050::kRegWhoAmI] = who_am_i;
    regs[mpu6050::kRegPwrMgmt1] = 0x40;  // powers up asleep
  }
  bool write(uint8_t addr, uint8_t reg, const uint8_t* data, size_t len) override {
    if (nack || addr != mpu6050::kAddress) return false;
    for (size_t i = 0; i < len; ++i) {
      regs[(reg + i) & 0xFF] = data[i];
      writes.emplace_back(static_cast<uint8_t>(reg + i), data[i]);
    }
    return true;
  }
  bool read(uint8_t addr, uint8_t reg, uint8_t* out, size_t len) override {
    if (nack || addr != mpu6050::kAddress) return false;
    ++reads;
    last_read_len = len;
    for (size_t i = 0; i < len; ++i) out[i] = regs[(reg + i) & 0xFF];
    return true;
  }
  std::array<uint8_t, 256> regs{};
  std::vector<std::pair<uint8_t, uint8_t>> writes;
  bool nack = false;
  int reads = 0;
  size_t last_read_len = 0;
};

}  // namespace gaitlab::pi
