#pragma once
// What the Mega firmware reports in CAPABILITIES. Portable so the host tests check it against the
// emulator's robot (the firmware must not include sim code; the test compares the two).
#include <stdint.h>

#include "firmware/core/hal.hpp"
#include "firmware/mega/adxl345.hpp"
#include "firmware/mega/board_pins.hpp"

namespace gaitlab {
namespace mega {

constexpr uint8_t kFwMajor = 0;
constexpr uint8_t kFwMinor = 1;
constexpr uint8_t kFwPatch = 0;
// Soft limits in full steps, the emulator's numbers (sim/mega/mega_model.hpp kJointLimits).
constexpr int16_t kHipKneeLimitSteps = 400;
constexpr int16_t kAnkleLimitSteps = 256;

inline node::BoardInfo mega_board_info(uint8_t reset_cause) {
  node::BoardInfo info = {};
  info.robot = proto::RobotKind::Mega;
  info.fw_major = kFwMajor;
  info.fw_minor = kFwMinor;
  info.fw_patch = kFwPatch;
  info.reset_cause = reset_cause;
  info.sensor = proto::SensorKind::Adxl345;
  info.accel_lsb_per_g = adxl345::kLsbPerG;
  info.up_axis = 0;  // sensor +X points up when the robot stands level, as the emulator mounts it
  info.up_sign = 1;
  info.joint_count = kJointCount;
  for (uint8_t j = 0; j < kJointCount; ++j) {
    // Protocol order L hip, L knee, L ankle, R hip, R knee, R ankle: ankles are joints 2 and 5.
    const int16_t limit = (j % 3 == 2) ? kAnkleLimitSteps : kHipKneeLimitSteps;
    info.joints[j].kind = proto::JointKind::StepperSteps;
    info.joints[j].min = static_cast<int16_t>(-limit);
    info.joints[j].max = limit;
  }
  return info;
}

}  // namespace mega
}  // namespace gaitlab
