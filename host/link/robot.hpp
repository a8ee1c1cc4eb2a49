#pragma once
// A robot as hostd sees it: capabilities, one command answered by one sample, and stop. The session
// over a transport implements it (host/link/session.hpp); tasks use only this interface.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/messages.hpp"

namespace gaitlab::host {

// The link failed in a way the caller can report: nothing answered, versions disagree, the port
// vanished. The message names the port and what was expected.
class LinkError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RobotSample {
  uint32_t counter = 0;
  double device_time_s = 0.0;
  std::array<double, 3> accel_g{};  // raw LSBs / accel_lsb_per_g, in the sensor's own axes
  std::vector<int16_t> positions;   // joint units (steps or µs)
  uint8_t flags = 0;                // proto::kSample*
  bool clamped() const { return flags & proto::kSampleClamped; }
  bool moved() const { return flags & proto::kSampleMoved; }
  bool estopped() const { return flags & proto::kSampleEstopped; }
};

// Tilt of the sensor's up axis from the measured gravity direction, in degrees (0 = level; 90 for
// a zero reading: free fall or a dead sensor count as the worst tilt).
inline double tilt_deg(const RobotSample& s, int up_axis) {
  const auto& a = s.accel_g;
  const double norm = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  if (norm < 1e-9) return 90.0;
  const double c = std::clamp(a[static_cast<size_t>(up_axis)] / norm, -1.0, 1.0);
  return std::acos(c) * 180.0 / 3.14159265358979323846;
}

class Robot {
 public:
  virtual ~Robot() = default;
  virtual const proto::Capabilities& capabilities() const = 0;
  // Sends one JOINT_COMMAND and waits for its SENSOR_SAMPLE. Throws LinkError.
  virtual RobotSample command(const proto::JointCommand& cmd) = 0;
  // Motors off now (ESTOP). Never throws: it runs on every exit path.
  virtual void stop() noexcept = 0;
  // Clears a latched e-stop (CLEAR_ESTOP). Throws LinkError.
  virtual void resume() = 0;
  // e.g. "serial /dev/ttyUSB0 @ 250000" or "emulator (pty /dev/pts/4)".
  virtual std::string describe() const = 0;
};

// The command of a task's step or reset. A sample flagged Estopped says the command did not run
// (the node's e-stop is latched): no learner may take it for what its action did.
inline RobotSample command_that_runs(Robot& robot, const proto::JointCommand& cmd) {
  RobotSample sample = robot.command(cmd);
  if (sample.estopped()) {
    throw LinkError(robot.describe() + ": the robot is e-stopped and did not run the command (a run clears " +
                    "the stop when it starts; something stopped it since)");
  }
  return sample;
}

}  // namespace gaitlab::host
