#pragma once
// The InvenSense MPU6050 (register map rev 4.2; docs/brat.md, "The MPU6050"): start-up that wakes it
// at +-2 g with the 44 Hz low-pass, and one 14-byte burst per sample.
#include <cstdint>

#include "firmware/pi/i2c_bus.hpp"

namespace gaitlab::pi {

namespace mpu6050 {
constexpr uint8_t kAddress = 0x68;
constexpr uint8_t kRegSmplrtDiv = 0x19;
constexpr uint8_t kRegConfig = 0x1A;
constexpr uint8_t kRegAccelConfig = 0x1C;
constexpr uint8_t kRegAccelXoutH = 0x3B;
constexpr uint8_t kRegPwrMgmt1 = 0x6B;
constexpr uint8_t kRegWhoAmI = 0x75;
constexpr uint8_t kWhoAmI = 0x68;
constexpr uint8_t kConfigDlpf44Hz = 0x03;
constexpr uint8_t kSmplrtDiv = 0x04;  // 1 kHz (DLPF on) / (1 + 4) = 200 Hz
constexpr uint16_t kLsbPerG = 16384;  // AFS_SEL 0, +-2 g
constexpr size_t kBurstBytes = 14;    // accel xyz, temperature, gyro xyz
}  // namespace mpu6050

enum class Mpu6050Status : uint8_t {
  Ok,
  Missing,  // NACK or a WHO_AM_I other than 0x68: FAULT SensorMissing
  ReadFailed,
};

// High byte first, as every MPU6050 data register pair.
inline int16_t decode_be16(const uint8_t* p) {
  return static_cast<int16_t>(static_cast<uint16_t>((p[0] << 8) | p[1]));
}

class Mpu6050 {
 public:
  explicit Mpu6050(I2cBus& bus, uint8_t address = mpu6050::kAddress) : bus_(bus), address_(address) {}

  // WHO_AM_I, then wake, +-2 g, DLPF 44 Hz, 200 Hz sample rate.
  [[nodiscard]] Mpu6050Status init();
  // One 14-byte burst from ACCEL_XOUT_H; only accel is returned (the node samples accel only).
  [[nodiscard]] bool read_accel(int16_t raw[3]);
  bool ready() const { return ready_; }
  // The WHO_AM_I the last init() read (0 when the bus NACKed).
  uint8_t last_who_am_i() const { return who_am_i_; }

 private:
  bool write_reg(uint8_t reg, uint8_t value) { return bus_.write(address_, reg, &value, 1); }

  I2cBus& bus_;
  uint8_t address_;
  uint8_t who_am_i_ = 0;
  bool ready_ = false;
};

}  // namespace gaitlab::pi
