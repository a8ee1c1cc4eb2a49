#pragma once
// Six 28BYJ-48 steppers through ULN2003A drivers, stepped together by one timer ISR calling tick().
// Positions and targets are kept in half-steps internally and reported in full steps (2048 per output
// turn, the protocol's unit). Every joint ramps linearly from a start speed up to its rate limit and
// back down onto its target; coils are released when idle unless hold is on, and on stop().
// The main-loop methods must run with the tick ISR blocked (avr_board.cpp wraps them in ATOMIC_BLOCK),
// except plan(), which is why a move is split into snapshot_positions(), plan() and apply().
#include <stdint.h>

#include "firmware/mega/board_pins.hpp"

namespace gaitlab {
namespace mega {

constexpr uint8_t kPortCount = 7;  // Port::A .. Port::L

class StepperBank {
 public:
  static constexpr uint16_t kTickHz = 4000;
  // SPEC §6: reliable unloaded rates reach ~1000 half-steps/s; default 500 full steps/s.
  static constexpr int32_t kDefaultRateFullStepsPerS = 500;
  // A 28BYJ-48 starts and stops at this rate without a ramp; the ramp covers the rest.
  static constexpr uint16_t kStartHalfStepsPerS = 200;
  static constexpr uint16_t kRampHalfStepsPerS2 = 8000;
  static constexpr uint16_t kRampPerTick = kRampHalfStepsPerS2 / kTickHz;
  static_assert(kRampHalfStepsPerS2 % kTickHz == 0, "the ramp must be a whole increment per tick");
  static_assert(kJointCount == 6, "the Mega biped has six steppers");

  StepperBank();

  // Main-loop side ------------------------------------------------------------------------------
  // What a move decides for joints 0..count-1: each target and cruise speed (half-steps, /s).
  struct MovePlan {
    uint8_t count;
    int16_t target_hs[kJointCount];
    uint16_t cruise_hs[kJointCount];
  };
  // Absolute targets in full steps for joints 0..count-1 (others keep theirs). duration_ms > 0 lowers
  // each joint's speed so that all of them arrive together at about duration_ms.
  // = apply(plan(targets, count, duration_ms, snapshot)) with no tick in between.
  void move(const int16_t* targets_full, uint8_t count, uint16_t duration_ms);
  // Every joint's position in half-steps, for plan() to measure distances from. ISR blocked.
  void snapshot_positions(int16_t from_hs[kJointCount]) const;
  // The trapezoid arithmetic of a move, in float (~13 000 cycles on the AVR for six joints). Reads only from_hs and
  // the rate limit, which the ISR never writes, so it runs with the ISR enabled.
  MovePlan plan(const int16_t* targets_full, uint8_t count, uint16_t duration_ms,
                const int16_t from_hs[kJointCount]) const;
  // Publishes a plan: new targets and cruise speeds, a stop-dead on reversal judged on the live
  // position, the braking decision. ~330 cycles for six joints; ISR blocked.
  void apply(const MovePlan& plan);
  // Stop where they are and release every coil (fault, e-stop, link timeout), even with hold on.
  void stop();
  bool busy() const;
  void read(int16_t* positions_full, uint8_t count) const;
  // Rate limit in full steps/s, 1..kTickHz/2 (one half-step per tick at most); false out of range.
  bool set_rate_limit(int32_t full_steps_per_s);
  void set_hold(bool hold) { hold_ = hold; }
  bool hold() const { return hold_; }
  uint16_t rate_limit_half_steps_per_s() const { return rate_limit_hs_; }

  // ISR side -------------------------------------------------------------------------------------
  // Returns whether any joint's coil outputs changed (the ISR rewrites the ports only then).
  bool tick();
  // IN1..IN4 of a joint's ULN2003A (bit 0 = IN1), 0 when its coils are released.
  uint8_t coils(uint8_t joint) const;
  // Output values for every port carrying coils, indexed by Port; only bits in coil_port_mask count.
  void port_values(uint8_t values[kPortCount]) const;
  // Bits of a port that belong to coils (constexpr so the ISR's masks fold to constants).
  static constexpr uint8_t coil_port_mask(Port port) {
    uint8_t mask = 0;
    for (uint8_t i = 0; i < kJointCount; ++i) {
      if (kCoilPins[i].port == port) mask = static_cast<uint8_t>(mask | (0x0F << kCoilPins[i].first_bit));
    }
    return mask;
  }

  // For tests and diagnostics.
  int16_t position_half_steps(uint8_t joint) const { return joints_[joint].pos_hs; }
  uint16_t speed_half_steps_per_s(uint8_t joint) const { return joints_[joint].speed_hs; }
  uint16_t cruise_half_steps_per_s(uint8_t joint) const { return joints_[joint].max_hs; }
  int16_t target_half_steps(uint8_t joint) const { return joints_[joint].target_hs; }
  bool energised(uint8_t joint) const { return joints_[joint].energised; }

 private:
  struct Joint {
    int16_t pos_hs = 0;
    int16_t target_hs = 0;
    uint16_t max_hs = 0;    // this move's cruise speed, <= rate limit
    uint16_t speed_hs = 0;  // 0 = at rest
    uint16_t phase = 0;     // accumulates speed each tick; a step is due every kTickHz
    int8_t dir = 0;
    bool braking = false;
    bool energised = false;
  };
  bool tick_joint(Joint& j);
  static bool should_brake(const Joint& j);

  Joint joints_[kJointCount];
  uint16_t rate_limit_hs_;
  bool hold_ = false;
};

}  // namespace mega
}  // namespace gaitlab
