#include "firmware/mega/adxl345.hpp"

namespace gaitlab {
namespace mega {

AccelStatus Adxl345::init() {
  status_ = AccelStatus::NotInitialised;
  uint8_t devid = 0;
  if (bus_.read_regs(address_, adxl345::kRegDevid, &devid, 1) != TwiResult::Ok) {
    status_ = AccelStatus::NoAnswer;
    return status_;
  }
  last_devid_ = devid;
  if (devid != adxl345::kDevid) {
    status_ = AccelStatus::WrongDevid;
    return status_;
  }
  // Measure last: the datasheet recommends configuring while in standby.
  const uint8_t writes[3][2] = {
      {adxl345::kRegDataFormat, adxl345::kDataFormatFullRes | adxl345::kDataFormatRange16g},
      {adxl345::kRegBwRate, adxl345::kBwRate100Hz},
      {adxl345::kRegPowerCtl, adxl345::kPowerCtlMeasure},
  };
  for (const auto& w : writes) {
    if (bus_.write_reg(address_, w[0], w[1]) != TwiResult::Ok) {
      status_ = AccelStatus::NoAnswer;
      return status_;
    }
  }
  status_ = AccelStatus::Ok;
  return status_;
}

bool Adxl345::read(int16_t raw[3]) {
  if (status_ != AccelStatus::Ok) return false;
  // One burst so the three axes come from the same sample (datasheet: "multiple-byte read").
  uint8_t b[6];
  if (bus_.read_regs(address_, adxl345::kRegDataX0, b, 6) != TwiResult::Ok) return false;
  for (uint8_t i = 0; i < 3; ++i) {
    raw[i] = static_cast<int16_t>(static_cast<uint16_t>(b[2 * i]) |
                                  static_cast<uint16_t>(b[2 * i + 1] << 8));
  }
  return true;
}

}  // namespace mega
}  // namespace gaitlab
