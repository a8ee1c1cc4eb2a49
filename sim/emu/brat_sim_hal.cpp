#include "sim/emu/brat_sim_hal.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace gaitlab::sim {

void apply_logical_pulses(BratModel& model, const std::array<double, 6>& logical_us) {
  std::array<double, 6> rad{};
  for (size_t j = 0; j < rad.size(); ++j) {
    rad[j] = BratModel::pulse_to_rad(logical_us[j] > 0.0 ? logical_us[j] : 1500.0);
  }
  model.set_targets(rad);
}

BratSimHal::BratSimHal(BratModel& model, const std::array<proto::JointSpec, kJoints>& limits)
    : model_(model), limits_(limits) {
  stand_neutral();
}

void BratSimHal::stand_neutral() {
  std::string line;
  for (int j = 0; j < kJoints; ++j) line += "#" + std::to_string(j) + "P1500";
  send_line(line + "\r");
}

void BratSimHal::send_line(const std::string& line) {
  ssc32_.receive(reinterpret_cast<const uint8_t*>(line.data()), line.size());
  ssc32_.take_output();  // group moves answer nothing; nothing else is sent from here
}

void BratSimHal::joints_move(const int16_t* targets, uint8_t count, uint16_t duration_ms) {
  std::string line;
  for (int j = 0; j < std::min<int>(count, kJoints); ++j) {
    line += "#" + std::to_string(j) + "P" + std::to_string(targets[j]);
  }
  if (line.empty()) return;
  if (duration_ms > 0) line += "T" + std::to_string(duration_ms);
  send_line(line + "\r");
}

bool BratSimHal::joints_busy() { return ssc32_.moving(); }

void BratSimHal::joints_read(int16_t* positions, uint8_t count) {
  for (uint8_t j = 0; j < count; ++j) {
    // QP reads back pulse / 10: the resolution brat-node gets from the real controller.
    positions[j] = j < kJoints ? static_cast<int16_t>(std::lround(ssc32_.pulse_us(j) / 10.0) * 10) : 0;
  }
}

void BratSimHal::joints_stop() {
  std::string line;
  for (int j = 0; j < kJoints; ++j) {
    line += "#" + std::to_string(j) + "P" + std::to_string(std::lround(ssc32_.pulse_us(j)));
  }
  send_line(line + "\r");
}

bool BratSimHal::accel_read(int16_t raw[3]) {
  const std::array<double, 3> g = model_.accel_g();
  for (int i = 0; i < 3; ++i) {
    raw[i] = static_cast<int16_t>(std::clamp(std::lround(g[static_cast<size_t>(i)] * kLsbPerG), -32768L, 32767L));
  }
  return true;
}

void BratSimHal::step_physics() {
  const double dt = model_.dt_s();
  ssc32_.advance(dt);
  std::array<double, 6> pulses{};
  for (int j = 0; j < kJoints; ++j) pulses[static_cast<size_t>(j)] = ssc32_.pulse_us(j);
  apply_logical_pulses(model_, pulses);
  model_.step();
  ++steps_;
  now_us_ += static_cast<uint64_t>(dt * 1e6 + 0.5);
}

node::BoardInfo BratSimHal::board_info() const {
  node::BoardInfo info{};
  info.robot = proto::RobotKind::Brat;
  info.fw_major = 0;
  info.fw_minor = 1;
  info.fw_patch = 0;
  info.reset_cause = 0;
  info.sensor = proto::SensorKind::Mpu6050;
  info.accel_lsb_per_g = kLsbPerG;
  info.up_axis = 2;  // mounted level, +Z up (docs/brat.md)
  info.up_sign = 1;
  info.joint_count = kJoints;
  for (int j = 0; j < kJoints; ++j) info.joints[j] = limits_[static_cast<size_t>(j)];
  return info;
}

}  // namespace gaitlab::sim
