#include "sim/emu/brat_sim_hal.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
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
  for (int j = 0; j < kJoints; ++j) channels_.push_back(j);
  stand_neutral();
}

void BratSimHal::check(pi::Ssc32Status status, const char* what) {
  if (status != pi::Ssc32Status::Ok) {
    throw std::logic_error(std::string("BratSimHal: ") + what + " over the in-memory SSC-32 link: " +
                           pi::ssc32_status_name(status));
  }
}

void BratSimHal::stand_neutral() {
  std::vector<pi::ChannelPulse> group;
  for (int ch : channels_) group.push_back({ch, 1500});
  check(driver_.move(group, 0), "neutral");
}

void BratSimHal::joints_move(const int16_t* targets, uint8_t count, uint16_t duration_ms) {
  std::vector<pi::ChannelPulse> group;
  for (int j = 0; j < std::min<int>(count, kJoints); ++j) group.push_back({channels_[static_cast<size_t>(j)], targets[j]});
  if (group.empty()) return;
  check(driver_.move(group, duration_ms), "move");
}

bool BratSimHal::joints_busy() {
  bool moving = true;
  check(driver_.busy(moving), "Q");
  return moving;
}

void BratSimHal::joints_read(int16_t* positions, uint8_t count) {
  std::vector<int> pulses;
  check(driver_.read_pulses(channels_, pulses), "QP");
  for (uint8_t j = 0; j < count; ++j) positions[j] = j < kJoints ? static_cast<int16_t>(pulses[j]) : 0;
}

void BratSimHal::joints_stop() { check(driver_.hold(channels_), "hold"); }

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
