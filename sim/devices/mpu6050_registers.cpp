#include "sim/devices/mpu6050_registers.hpp"

#include <algorithm>
#include <cmath>

namespace gaitlab::sim {
namespace {

// InvenSense MPU-6000/6050 Register Map and Descriptions, rev 4.2.
constexpr uint8_t kRegGyroConfig = 0x1B;
constexpr uint8_t kRegAccelConfig = 0x1C;
constexpr uint8_t kRegAccelXoutH = 0x3B;
constexpr uint8_t kRegTempOutH = 0x41;
constexpr uint8_t kRegGyroXoutH = 0x43;
constexpr uint8_t kRegGyroZoutL = 0x48;
constexpr uint8_t kRegPwrMgmt1 = 0x6B;
constexpr uint8_t kRegWhoAmI = 0x75;

constexpr uint8_t kPwrMgmt1Reset = 0x40;  // SLEEP set: the part powers up asleep
constexpr uint8_t kSleepBit = 0x40;
constexpr uint8_t kDeviceResetBit = 0x80;
constexpr uint8_t kWhoAmI = 0x68;

constexpr int kAccelLsbPerG[4] = {16384, 8192, 4096, 2048};
constexpr double kGyroLsbPerDps[4] = {131.0, 65.5, 32.8, 16.4};
constexpr double kTempOffsetC = 36.53;
constexpr double kTempLsbPerC = 340.0;

int range_index(uint8_t config) { return (config >> 3) & 0x03; }

bool read_only(size_t reg) {
  return (reg >= kRegAccelXoutH && reg <= kRegGyroZoutL) || reg == kRegWhoAmI;
}

int16_t saturate(double raw) {
  const double r = std::round(raw);
  if (std::isnan(r)) return 0;  // NaN physics reads as zero rather than an arbitrary cast
  return static_cast<int16_t>(std::clamp(r, -32768.0, 32767.0));
}

}  // namespace

Mpu6050Registers::Mpu6050Registers() { reset(); }

void Mpu6050Registers::reset() {
  regs_.fill(0);
  regs_[kRegPwrMgmt1] = kPwrMgmt1Reset;
  regs_[kRegWhoAmI] = kWhoAmI;
}

void Mpu6050Registers::write(uint8_t reg, const uint8_t* data, size_t len) {
  size_t r = reg;
  for (size_t i = 0; i < len; ++i, ++r) {
    if (r >= regs_.size() || read_only(r)) continue;
    if (r == kRegPwrMgmt1 && (data[i] & kDeviceResetBit)) {
      // DEVICE_RESET restores every register and clears itself; the rest of the burst is lost.
      reset();
      return;
    }
    regs_[r] = data[i];
  }
}

void Mpu6050Registers::read(uint8_t reg, uint8_t* out, size_t len) {
  size_t r = reg;
  for (size_t i = 0; i < len; ++i, ++r) out[i] = r < regs_.size() ? regs_[r] : 0;
}

void Mpu6050Registers::set_sample(const std::array<double, 3>& accel_g, const std::array<double, 3>& gyro_dps,
                                  double temp_c) {
  if (asleep()) return;
  const double accel_lsb = accel_lsb_per_g();
  const double gyro_lsb = gyro_lsb_per_dps();
  for (size_t i = 0; i < 3; ++i) {
    put_int16(static_cast<uint8_t>(kRegAccelXoutH + 2 * i), saturate(accel_g[i] * accel_lsb));
    put_int16(static_cast<uint8_t>(kRegGyroXoutH + 2 * i), saturate(gyro_dps[i] * gyro_lsb));
  }
  put_int16(kRegTempOutH, saturate((temp_c - kTempOffsetC) * kTempLsbPerC));
}

bool Mpu6050Registers::asleep() const { return (regs_[kRegPwrMgmt1] & kSleepBit) != 0; }

int Mpu6050Registers::accel_lsb_per_g() const { return kAccelLsbPerG[range_index(regs_[kRegAccelConfig])]; }

double Mpu6050Registers::gyro_lsb_per_dps() const { return kGyroLsbPerDps[range_index(regs_[kRegGyroConfig])]; }

void Mpu6050Registers::put_int16(uint8_t reg, int16_t value) {
  const uint16_t bits = static_cast<uint16_t>(value);
  regs_[reg] = static_cast<uint8_t>(bits >> 8);
  regs_[static_cast<size_t>(reg) + 1] = static_cast<uint8_t>(bits & 0xFF);
}

}  // namespace gaitlab::sim
