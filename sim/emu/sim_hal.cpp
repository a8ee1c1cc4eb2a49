#include "sim/emu/sim_hal.hpp"

#include <algorithm>
#include <cstdlib>

namespace gaitlab::sim {

SimHal::SimHal(MegaModel& model, double settle_s) : model_(model), settle_s_(settle_s) {}

size_t SimHal::serial_read(uint8_t* buf, size_t cap) {
  const size_t n = std::min(cap, from_host_.size());
  std::copy_n(from_host_.begin(), n, buf);
  from_host_.erase(from_host_.begin(), from_host_.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

size_t SimHal::serial_write(const uint8_t* data, size_t len) {
  to_host_.insert(to_host_.end(), data, data + len);
  return len;
}

void SimHal::joints_move(const int16_t* targets, uint8_t count, uint16_t duration_ms) {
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

bool SimHal::joints_busy() { return moving_; }

void SimHal::joints_read(int16_t* positions, uint8_t count) {
  int16_t p[MegaModel::kJoints];
  model_.positions(p);
  for (uint8_t i = 0; i < count; ++i) positions[i] = i < MegaModel::kJoints ? p[i] : 0;
}

void SimHal::joints_stop() {
  model_.release();
  moving_ = false;
}

bool SimHal::accel_read(int16_t raw[3]) {
  model_.accel_raw(raw);
  return true;
}

bool SimHal::apply_config(proto::ConfigKey key, int32_t value) {
  switch (key) {
    case proto::ConfigKey::StepRateHz: model_.set_step_rate(value); return true;
    case proto::ConfigKey::HoldCoils: hold_coils_ = value != 0; return true;
    default: return true;
  }
}

void SimHal::on_event(node::Event event, uint16_t detail) {
  if (on_event_) on_event_(event, detail);
}

void SimHal::push_from_host(const uint8_t* data, size_t len) { from_host_.insert(from_host_.end(), data, data + len); }

size_t SimHal::take_for_host(uint8_t* out, size_t cap) {
  const size_t n = std::min(cap, to_host_.size());
  std::copy_n(to_host_.begin(), n, out);
  to_host_.erase(to_host_.begin(), to_host_.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

void SimHal::step_physics() {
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

}  // namespace gaitlab::sim
