#include "sim/emu/sim_hal.hpp"

#include <algorithm>
#include <cstdlib>

namespace gaitlab::sim {

MegaSimHal::MegaSimHal(MegaModel& model, double settle_s) : model_(model), settle_s_(settle_s) {}

size_t SimHalBase::serial_read(uint8_t* buf, size_t cap) {
  const size_t n = std::min(cap, from_host_.size());
  std::copy_n(from_host_.begin(), n, buf);
  from_host_.erase(from_host_.begin(), from_host_.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

size_t SimHalBase::serial_write(const uint8_t* data, size_t len) {
  to_host_.insert(to_host_.end(), data, data + len);
  return len;
}

void MegaSimHal::joints_move(const int16_t* targets, uint8_t count, uint16_t duration_ms) {
  int16_t t[MegaModel::kJoints];
  int16_t now[MegaModel::kJoints];
  model_.positions(now);
  double rates[MegaModel::kJoints];
  for (int i = 0; i < MegaModel::kJoints; ++i) {
    t[i] = i < count ? targets[i] : now[i];
    rates[i] = 0.0;  // the rate limit
    // A duration longer than the rate-limited move spreads the move over it: each joint gets the
    // rate that makes it arrive at the end (the ramp adds a few ms).
    const int distance = std::abs(t[i] - now[i]);
    if (duration_ms > 0 && distance > 0) {
      const double rate = distance / (duration_ms / 1000.0);
      if (rate < model_.step_rate()) rates[i] = rate;
    }
  }
  model_.set_targets(t, rates);
  moving_ = true;
  settle_left_s_ = settle_s_;
}

bool MegaSimHal::joints_busy() { return moving_; }

void MegaSimHal::joints_read(int16_t* positions, uint8_t count) {
  int16_t p[MegaModel::kJoints];
  model_.positions(p);
  for (uint8_t i = 0; i < count; ++i) positions[i] = i < MegaModel::kJoints ? p[i] : 0;
}

void MegaSimHal::joints_stop() {
  model_.release();
  moving_ = false;
}

bool MegaSimHal::accel_read(int16_t raw[3]) {
  model_.accel_raw(raw);
  return true;
}

bool MegaSimHal::apply_config(proto::ConfigKey key, int32_t value) {
  switch (key) {
    case proto::ConfigKey::StepRateHz: model_.set_step_rate(value); return true;
    case proto::ConfigKey::HoldCoils: hold_coils_ = value != 0; return true;
    default: return true;
  }
}

void SimHalBase::on_event(node::Event event, uint16_t detail) {
  if (on_event_) on_event_(event, detail);
}

void SimHalBase::push_from_host(const uint8_t* data, size_t len) { from_host_.insert(from_host_.end(), data, data + len); }

size_t SimHalBase::take_for_host(uint8_t* out, size_t cap) {
  const size_t n = std::min(cap, to_host_.size());
  std::copy_n(to_host_.begin(), n, out);
  to_host_.erase(to_host_.begin(), to_host_.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

void MegaSimHal::step_physics() {
  model_.step();
  now_us_ += static_cast<uint64_t>(model_.dt() * 1e6 + 0.5);
  if (moving_ && !model_.busy()) {
    settle_left_s_ -= model_.dt();
    if (settle_left_s_ <= 0.0) {
      moving_ = false;
      // The firmware releases the coils when idle unless HOLD_COILS is set; the gearbox holds.
      if (!hold_coils_) model_.release();
    }
  }
}

node::BoardInfo MegaSimHal::board_info() const {
  node::BoardInfo info{};
  info.robot = proto::RobotKind::Mega;
  info.fw_major = 0;
  info.fw_minor = 1;
  info.fw_patch = 0;
  info.reset_cause = 0;  // the emulator has no MCUSR
  info.sensor = proto::SensorKind::Adxl345;
  info.accel_lsb_per_g = 256;
  info.up_axis = 0;  // the ADXL345's +X points up (mega_model.hpp)
  info.up_sign = 1;
  info.joint_count = MegaModel::kJoints;
  for (int i = 0; i < MegaModel::kJoints; ++i) {
    info.joints[i].kind = proto::JointKind::StepperSteps;
    info.joints[i].min = MegaModel::kJointLimits[i].min_steps;
    info.joints[i].max = MegaModel::kJointLimits[i].max_steps;
  }
  return info;
}

}  // namespace gaitlab::sim
