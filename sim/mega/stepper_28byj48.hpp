#pragma once
// A 28BYJ-48 geared stepper behind a ULN2003A, as the firmware drives it: open loop, half-stepping,
// a rate limit with a short linear ramp (SPEC.md section 6: reliable rates are a few hundred to ~1000
// half-steps/s unloaded, so ramp and keep the limit a parameter).
#include <cstdint>

namespace gaitlab::sim {

class Stepper28byj48 {
 public:
  // The seed counts 2048 full steps per output turn (nominal 64:1 gearbox); the coils are driven
  // in half-steps, 4096 per turn. The real ratio (63.684:1) is ignored, as the seed does.
  static constexpr int kFullStepsPerTurn = 2048;
  static constexpr int kHalfStepsPerTurn = 2 * kFullStepsPerTurn;

  // max_rate in full steps/s; ramp_s is the time to reach max_rate from rest.
  explicit Stepper28byj48(double max_rate_steps_per_s = 500.0, double ramp_s = 0.02);

  // Starts a move to `target_steps` (full steps). rate_steps_per_s <= 0 or above the limit means
  // "as fast as the limit allows". Energises the coils.
  void set_target(int32_t target_steps, double rate_steps_per_s = 0.0);
  void set_max_rate(double max_rate_steps_per_s);
  double max_rate() const { return max_rate_steps_per_s_; }

  // Advances the coil sequence by dt_s of time.
  void update(double dt_s);

  bool busy() const { return half_steps_ != target_half_steps_ || external_moving_; }
  bool energised() const { return energised_; }
  // De-energises the coils; the position count stays (the gearbox keeps the shaft where it is).
  void release();
  // Puts the rotor where external coil drive says it is (hardware in the loop: the real firmware
  // steps the coils, so this model's own rate limit and ramp are bypassed). `moving` says whether
  // the external drive is stepping it (the motor then has its moving torque, not its holding one).
  void force_coil_state(int32_t half_steps, bool energised, bool moving = false);

  // Full steps the firmware has counted (rounded toward the start of the current half-step pair).
  int32_t position_steps() const;
  int32_t position_half_steps() const { return half_steps_; }
  int32_t target_steps() const { return target_half_steps_ / 2; }
  // Output-shaft angle of the current coil state, quantised to half-steps.
  double angle_rad() const;
  // Current stepping speed of the output shaft (signed).
  double velocity_rad_s() const;

 private:
  double max_rate_steps_per_s_;
  double ramp_s_;
  double move_rate_hs_ = 0.0;  // half-steps/s allowed for the current move
  double speed_hs_ = 0.0;      // current speed magnitude, half-steps/s
  double phase_ = 0.0;         // fraction of the next half-step already travelled, 0..1
  int32_t half_steps_ = 0;
  int32_t target_half_steps_ = 0;
  bool energised_ = false;
  bool external_moving_ = false;  // set only by force_coil_state
};

}  // namespace gaitlab::sim
