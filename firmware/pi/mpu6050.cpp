#include "firmware/pi/mpu6050.hpp"

namespace gaitlab::pi {

Mpu6050Status Mpu6050::init() {
  ready_ = false;
  who_am_i_ = 0;
  uint8_t id = 0;
  if (!bus_.read(address_, mpu6050::kRegWhoAmI, &id, 1)) return Mpu6050Status::Missing;
  who_am_i_ = id;
  if (id != mpu6050::kWhoAmI) return Mpu6050Status::Missing;
  // It powers up asleep (PWR_MGMT_1 = 0x40) with frozen data registers: wake it first.
  if (!write_reg(mpu6050::kRegPwrMgmt1, 0x00) || !write_reg(mpu6050::kRegAccelConfig, 0x00) ||
      !write_reg(mpu6050::kRegConfig, mpu6050::kConfigDlpf44Hz) ||
      !write_reg(mpu6050::kRegSmplrtDiv, mpu6050::kSmplrtDiv)) {
    return Mpu6050Status::Missing;
  }
  ready_ = true;
  return Mpu6050Status::Ok;
}

bool Mpu6050::read_accel(int16_t raw[3]) {
  if (!ready_) return false;
  uint8_t buf[mpu6050::kBurstBytes];
  if (!bus_.read(address_, mpu6050::kRegAccelXoutH, buf, sizeof buf)) return false;
  for (int i = 0; i < 3; ++i) raw[i] = decode_be16(buf + 2 * i);
  return true;
}

}  // namespace gaitlab::pi
