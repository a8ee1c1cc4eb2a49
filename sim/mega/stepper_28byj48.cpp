#include "sim/mega/stepper_28byj48.hpp"

#include <numbers>

#include "firmware/mega/board_pins.hpp"

namespace gaitlab::sim {

int Stepper28byj48::phase_of(uint8_t pattern) {
  for (int i = 0; i < 8; ++i) {
    if (mega::kHalfStepSequence[i] == pattern) return i;
  }
  return -1;
}

bool Stepper28byj48::drive(uint8_t pattern, uint64_t now_step) {
  forced_moving_ = false;
  if (pattern == 0) {
    energised_ = false;
    return true;
  }
  const int phase = phase_of(pattern);
  if (phase < 0) return false;
  // 1 forward, 7 backward, 0 the same phase; a jump of 2..6 (never sent by the firmware) pulls the
  // rotor to the nearest position of that phase, as the magnetic field would.
  const int delta = ((phase - phase_) % 8 + 8) % 8;
  const int32_t move = delta <= 4 ? delta : delta - 8;
  if (move != 0) {
    half_steps_ += move;
    stepped_ = true;
    last_step_at_ = now_step;
  }
  phase_ = phase;
  energised_ = true;
  return true;
}

void Stepper28byj48::force_coil_state(int32_t half_steps, bool energised, bool moving) {
  half_steps_ = half_steps;
  phase_ = ((half_steps % 8) + 8) % 8;
  energised_ = energised;
  forced_moving_ = energised && moving;
  stepped_ = false;
}

bool Stepper28byj48::moving(uint64_t now_step) const {
  if (!energised_) return false;
  return forced_moving_ || (stepped_ && now_step - last_step_at_ < kMovingWindowSteps);
}

double Stepper28byj48::angle_rad() const {
  return 2.0 * std::numbers::pi * half_steps_ / kHalfStepsPerTurn;
}

}  // namespace gaitlab::sim
