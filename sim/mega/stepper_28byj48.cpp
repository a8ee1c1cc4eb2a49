#include "sim/mega/stepper_28byj48.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace gaitlab::sim {

Stepper28byj48::Stepper28byj48(double max_rate_steps_per_s, double ramp_s)
    : max_rate_steps_per_s_(max_rate_steps_per_s), ramp_s_(std::max(ramp_s, 1e-6)) {}

void Stepper28byj48::set_max_rate(double max_rate_steps_per_s) {
  max_rate_steps_per_s_ = std::max(max_rate_steps_per_s, 1.0);
}

void Stepper28byj48::set_target(int32_t target_steps, double rate_steps_per_s) {
  const double limit = max_rate_steps_per_s_;
  const double rate = (rate_steps_per_s <= 0.0 || rate_steps_per_s > limit) ? limit : rate_steps_per_s;
  // A reversal starts from rest: a real stepper cannot carry its speed through a direction change.
  const int32_t new_target = 2 * target_steps;
  const bool reverses = busy() && ((new_target - half_steps_) > 0) != ((target_half_steps_ - half_steps_) > 0);
  if (reverses || !busy()) {
    speed_hs_ = 0.0;
    phase_ = 0.0;
  }
  target_half_steps_ = new_target;
  move_rate_hs_ = 2.0 * rate;
  energised_ = true;
}

void Stepper28byj48::release() {
  energised_ = false;
  target_half_steps_ = half_steps_;
  speed_hs_ = 0.0;
  phase_ = 0.0;
}

void Stepper28byj48::update(double dt_s) {
  if (!energised_ || !busy()) {
    speed_hs_ = 0.0;
    phase_ = 0.0;
    return;
  }
  const double accel_hs = move_rate_hs_ / ramp_s_;
  const double remaining = std::abs(target_half_steps_ - half_steps_) - phase_;
  // Trapezoidal profile: accelerate up to the move's rate, brake so that the speed reaches zero at
  // the target. Never faster than the rate, so a move of n steps takes at least n / rate.
  const double braking = std::sqrt(2.0 * accel_hs * std::max(remaining, 0.0));
  speed_hs_ = std::min({speed_hs_ + accel_hs * dt_s, move_rate_hs_, std::max(braking, accel_hs * dt_s)});
  phase_ += speed_hs_ * dt_s;
  const int32_t dir = target_half_steps_ > half_steps_ ? 1 : -1;
  while (phase_ >= 1.0 && busy()) {
    half_steps_ += dir;
    phase_ -= 1.0;
  }
  if (!busy()) {
    speed_hs_ = 0.0;
    phase_ = 0.0;
  }
}

void Stepper28byj48::force_coil_state(int32_t half_steps, bool energised, bool moving) {
  half_steps_ = half_steps;
  target_half_steps_ = half_steps;
  energised_ = energised;
  external_moving_ = energised && moving;
  speed_hs_ = 0.0;
  phase_ = 0.0;
}

int32_t Stepper28byj48::position_steps() const {
  // Floor division so that the count is monotonic through zero.
  return half_steps_ >= 0 ? half_steps_ / 2 : -((-half_steps_ + 1) / 2);
}

double Stepper28byj48::angle_rad() const {
  return 2.0 * std::numbers::pi * half_steps_ / kHalfStepsPerTurn;
}

double Stepper28byj48::velocity_rad_s() const {
  if (!busy()) return 0.0;
  const double dir = target_half_steps_ > half_steps_ ? 1.0 : -1.0;
  return dir * 2.0 * std::numbers::pi * speed_hs_ / kHalfStepsPerTurn;
}

}  // namespace gaitlab::sim
