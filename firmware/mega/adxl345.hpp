#pragma once
// ADXL345 accelerometer on I2C (Analog Devices datasheet Rev. G, register map Table 19).
#include <stdint.h>

#include "common/compat.hpp"
#include "firmware/mega/twi_master.hpp"

namespace gaitlab {
namespace mega {

namespace adxl345 {
constexpr uint8_t kRegDevid = 0x00;
constexpr uint8_t kRegBwRate = 0x2C;
constexpr uint8_t kRegPowerCtl = 0x2D;
constexpr uint8_t kRegDataFormat = 0x31;
constexpr uint8_t kRegDataX0 = 0x32;  // X0 X1 Y0 Y1 Z0 Z1, little-endian int16

constexpr uint8_t kDevid = 0xE5;
constexpr uint8_t kBwRate100Hz = 0x0A;
constexpr uint8_t kPowerCtlMeasure = 0x08;
constexpr uint8_t kDataFormatFullRes = 0x08;
constexpr uint8_t kDataFormatRange16g = 0x03;
// Full resolution keeps 3.9 mg/LSB on every range (13 bits at +-16 g): 1 g = 256 LSB.
constexpr uint16_t kLsbPerG = 256;
}  // namespace adxl345

enum class AccelStatus : uint8_t {
  Ok = 0,
  NotInitialised,
  NoAnswer,   // the bus failed: no device at the address or a dead bus
  WrongDevid, // something answered, but not an ADXL345
};

class Adxl345 {
 public:
  Adxl345(I2cBus& bus, uint8_t address) : bus_(bus), address_(address) {}

  // Identifies the device and configures full resolution, +-16 g, 100 Hz, measure mode.
  GAITLAB_NODISCARD AccelStatus init();
  // Raw LSBs (X, Y, Z); false (and `raw` untouched) unless init() succeeded and the read did too.
  GAITLAB_NODISCARD bool read(int16_t raw[3]);

  AccelStatus status() const { return status_; }
  bool ready() const { return status_ == AccelStatus::Ok; }
  uint8_t last_devid() const { return last_devid_; }

 private:
  I2cBus& bus_;
  uint8_t address_;
  AccelStatus status_ = AccelStatus::NotInitialised;
  uint8_t last_devid_ = 0;
};

}  // namespace mega
}  // namespace gaitlab
