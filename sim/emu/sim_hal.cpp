#include "sim/emu/sim_hal.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace gaitlab::sim {

namespace {

uint32_t whole_ticks_per_step(double dt_s) {
  const double ticks = dt_s * mega::StepperBank::kTickHz;
  const double whole = std::round(ticks);
  if (whole < 1.0 || std::abs(ticks - whole) > 1e-9) {
    throw std::invalid_argument("MegaSimHal: physics dt " + std::to_string(dt_s) + " s is not a whole number of " +
                                std::to_string(mega::StepperBank::kTickHz) + " Hz stepper ticks");
  }
  return static_cast<uint32_t>(whole);
}

}  // namespace

MegaSimHal::MegaSimHal(MegaModel& model) : model_(model), ticks_per_step_(whole_ticks_per_step(model.dt())) {
  write_coils();
}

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
  // In lockstep the bank is frozen between commands, but on the board a command reaches it no
  // sooner than the last sample has left and the command has come in (>= 2.6 ms at 250 000 baud):
  // the bank has ticked since its arrival, and its first idle tick released the coils. A move
  // planned on the arrival tick instead ramps differently (232 ticks for 10 steps, not 248).
  if (!bank_.busy() && bank_.tick()) write_coils();
  bank_.move(targets, count, duration_ms);
}

bool MegaSimHal::joints_busy() { return bank_.busy(); }

void MegaSimHal::joints_read(int16_t* positions, uint8_t count) {
  const uint8_t n = std::min<uint8_t>(count, mega::kJointCount);
  bank_.read(positions, n);
  for (uint8_t i = n; i < count; ++i) positions[i] = 0;
}

void MegaSimHal::joints_stop() {
  bank_.stop();
  write_coils();  // now, not at the next tick: the e-stop / link-loss path, as on the board
}

bool MegaSimHal::accel_read(int16_t raw[3]) {
  model_.accel_raw(raw);
  return true;
}

bool MegaSimHal::apply_config(proto::ConfigKey key, int32_t value) {
  if (key == proto::ConfigKey::StepRateHz) return bank_.set_rate_limit(value);
  if (key == proto::ConfigKey::HoldCoils) bank_.set_hold(value != 0);
  return true;
}

void MegaSimHal::write_coils() {
  for (uint8_t j = 0; j < mega::kJointCount; ++j) (void)model_.drive_coils(j, bank_.coils(j));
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
  // The bank's ticks land inside the step the physics then integrates: a coil change is seen at
  // most one step (1 ms) late, and a move ends on the step boundary after the bank's last tick.
  for (uint32_t t = 0; t < ticks_per_step_; ++t) {
    if (bank_.tick()) write_coils();
  }
  model_.step();
  now_us_ += static_cast<uint64_t>(model_.dt() * 1e6 + 0.5);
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
