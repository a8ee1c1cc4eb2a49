#pragma once
// A 28BYJ-48 geared stepper behind a ULN2003A, as its coils drive it. The motor has no timing of its
// own: the rotor sits at the half-step its energised coil pattern selects, so every rate, ramp and
// stop comes from whatever drives the coils (the firmware's StepperBank, in the emulator or on
// simavr's pins). One ramp, the firmware's, and no second one here.
#include <cstdint>

namespace gaitlab::sim {

class Stepper28byj48 {
 public:
  // The seed counts 2048 full steps per output turn (nominal 64:1 gearbox); the coils are driven
  // in half-steps, 4096 per turn. The real ratio (63.684:1) is ignored, as the seed does.
  static constexpr int kFullStepsPerTurn = 2048;
  static constexpr int kHalfStepsPerTurn = 2 * kFullStepsPerTurn;

  // Where `pattern` (IN1..IN4, bit 0 = IN1) sits in the half-step sequence, -1 when it is none of
  // its eight patterns (0, two opposite coils, three coils).
  static int phase_of(uint8_t pattern);

  // The ULN2003A's inputs now, at physics step `now_step`. 0 releases the coils (the gearbox keeps
  // the shaft where it is). A valid pattern pulls the rotor to the nearest half-step showing that
  // phase: one step either way while stepping, none when re-energised where it was released.
  // Returns false for a pattern that is not a half step; the rotor then keeps its position.
  bool drive(uint8_t pattern, uint64_t now_step);
  // The HIL's decoder has already counted the steps from simavr's pins: the rotor is at
  // `half_steps`, and `moving` says whether it is being stepped (moving torque, not holding).
  void force_coil_state(int32_t half_steps, bool energised, bool moving);

  bool energised() const { return energised_; }
  // Stepped within the last kMovingWindowSteps physics steps: the motor then has its moving
  // (pull-out) torque rather than the self-locking gearbox's holding torque.
  bool moving(uint64_t now_step) const;
  int32_t half_steps() const { return half_steps_; }
  // Output-shaft angle of the current coil state, quantised to half-steps.
  double angle_rad() const;

  // 5 ms at the model's 1 ms step, the gap between two steps at the firmware's ramp start speed
  // (200 half-steps/s); the HIL (sim/avr) uses the same window on simavr's cycle count.
  static constexpr uint64_t kMovingWindowSteps = 5;

 private:
  int32_t half_steps_ = 0;
  int phase_ = 0;  // of the last valid pattern; the rotor's position 0 is phase 0
  bool energised_ = false;
  bool forced_moving_ = false;
  bool stepped_ = false;
  uint64_t last_step_at_ = 0;
};

}  // namespace gaitlab::sim
