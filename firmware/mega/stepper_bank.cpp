#include "firmware/mega/stepper_bank.hpp"

#include <math.h>

namespace gaitlab {
namespace mega {

namespace {
uint16_t abs_diff(int16_t a, int16_t b) {
  const int32_t d = static_cast<int32_t>(a) - b;
  return static_cast<uint16_t>(d < 0 ? -d : d);
}
uint16_t min_u16(uint16_t a, uint16_t b) { return a < b ? a : b; }
}  // namespace

StepperBank::StepperBank()
    : rate_limit_hs_(static_cast<uint16_t>(2 * kDefaultRateFullStepsPerS)) {
  for (Joint& j : joints_) j.max_hs = rate_limit_hs_;
}

bool StepperBank::set_rate_limit(int32_t full_steps_per_s) {
  if (full_steps_per_s < 1 || full_steps_per_s > kTickHz / 2) return false;
  rate_limit_hs_ = static_cast<uint16_t>(2 * full_steps_per_s);
  for (Joint& j : joints_) j.max_hs = min_u16(j.max_hs, rate_limit_hs_);
  return true;
}

void StepperBank::move(const int16_t* targets_full, uint8_t count, uint16_t duration_ms) {
  int16_t from_hs[kJointCount];
  snapshot_positions(from_hs);
  apply(plan(targets_full, count, duration_ms, from_hs));
}

void StepperBank::snapshot_positions(int16_t from_hs[kJointCount]) const {
  for (uint8_t i = 0; i < kJointCount; ++i) from_hs[i] = joints_[i].pos_hs;
}

StepperBank::MovePlan StepperBank::plan(const int16_t* targets_full, uint8_t count,
                                        uint16_t duration_ms,
                                        const int16_t from_hs[kJointCount]) const {
  MovePlan p;
  p.count = count > kJointCount ? kJointCount : count;
  const float a = kRampHalfStepsPerS2;
  const float t_s = duration_ms / 1000.0f;
  for (uint8_t i = 0; i < p.count; ++i) {
    const int16_t target = static_cast<int16_t>(targets_full[i] * 2);
    p.target_hs[i] = target;
    uint16_t cruise = rate_limit_hs_;
    const uint16_t d = abs_diff(target, from_hs[i]);
    if (duration_ms > 0 && d > 0) {
      // Trapezoid over d half-steps in t with ramp a: d = v t - v^2 / a  =>  v = (a t - sqrt(a^2 t^2 -
      // 4 a d)) / 2. No real root: even the limit cannot make it, so go at the limit.
      const float disc = a * a * t_s * t_s - 4.0f * a * d;
      if (disc >= 0.0f) {
        const float v = (a * t_s - sqrtf(disc)) / 2.0f;
        if (v < cruise) cruise = v < 1.0f ? 1 : static_cast<uint16_t>(v + 0.5f);
      }
    }
    p.cruise_hs[i] = cruise;
  }
  return p;
}

void StepperBank::apply(const MovePlan& p) {
  for (uint8_t i = 0; i < p.count && i < kJointCount; ++i) {
    Joint& j = joints_[i];
    const int16_t target = p.target_hs[i];
    // A reversal stops dead first (one tick), then starts again from the start speed: at 28BYJ-48
    // speeds the gearbox takes that without losing steps, and it never overshoots the old target.
    if (j.dir != 0 && ((target - j.pos_hs) * j.dir) <= 0) {
      j.speed_hs = 0;
      j.dir = 0;
      j.phase = 0;
    }
    j.target_hs = target;
    j.max_hs = p.cruise_hs[i];
    if (j.speed_hs != 0) j.braking = should_brake(j);
  }
}

void StepperBank::stop() {
  for (Joint& j : joints_) {
    j.target_hs = j.pos_hs;
    j.speed_hs = 0;
    j.dir = 0;
    j.phase = 0;
    j.braking = false;
    j.energised = false;
  }
}

bool StepperBank::busy() const {
  for (const Joint& j : joints_) {
    if (j.pos_hs != j.target_hs || j.speed_hs != 0) return true;
  }
  return false;
}

void StepperBank::read(int16_t* positions_full, uint8_t count) const {
  if (count > kJointCount) count = kJointCount;
  for (uint8_t i = 0; i < count; ++i) positions_full[i] = static_cast<int16_t>(joints_[i].pos_hs / 2);
}

bool StepperBank::tick() {
  bool changed = false;
  for (Joint& j : joints_) changed |= tick_joint(j);
  return changed;
}

bool StepperBank::should_brake(const Joint& j) {
  // Decelerate once the distance to slow from here down to the start speed, (v^2 - vs^2) / 2a,
  // reaches what is left. Evaluated when a step lands (the only time `remaining` changes), which
  // keeps the 32-bit products out of most ticks; the decision is at most one step late.
  const uint16_t start = min_u16(kStartHalfStepsPerS, j.max_hs);
  const uint16_t remaining = abs_diff(j.target_hs, j.pos_hs);
  const uint32_t v2 = static_cast<uint32_t>(j.speed_hs) * j.speed_hs;
  const uint32_t vs2 = static_cast<uint32_t>(start) * start;
  return v2 >= vs2 + 2UL * kRampHalfStepsPerS2 * remaining;
}

bool StepperBank::tick_joint(Joint& j) {
  const uint16_t start = min_u16(kStartHalfStepsPerS, j.max_hs);
  if (j.speed_hs == 0) {
    if (j.pos_hs == j.target_hs) {
      // Idle: the gearbox self-locks, so the coils only burn power unless hold is asked for.
      if (!hold_ && j.energised) {
        j.energised = false;
        return true;
      }
      return false;
    }
    const bool was_energised = j.energised;
    j.energised = true;
    j.dir = j.target_hs > j.pos_hs ? 1 : -1;
    j.speed_hs = start;
    j.phase = 0;
    j.braking = should_brake(j);
    if (!was_energised) return true;  // coils on at the current phase first; step from next tick
  } else if (j.braking || j.speed_hs > j.max_hs) {
    j.speed_hs = j.speed_hs > start + kRampPerTick ? j.speed_hs - kRampPerTick : start;
    if (!j.braking && j.speed_hs < j.max_hs) j.speed_hs = j.max_hs;  // slowed to a lowered limit
  } else if (j.speed_hs < j.max_hs) {
    j.speed_hs = min_u16(static_cast<uint16_t>(j.speed_hs + kRampPerTick), j.max_hs);
  }
  j.phase = static_cast<uint16_t>(j.phase + j.speed_hs);
  if (j.phase >= kTickHz) {
    j.phase = static_cast<uint16_t>(j.phase - kTickHz);
    j.pos_hs = static_cast<int16_t>(j.pos_hs + j.dir);
    if (j.pos_hs == j.target_hs) {
      j.speed_hs = 0;
      j.dir = 0;
      j.phase = 0;
    } else {
      j.braking = should_brake(j);
    }
    return true;
  }
  return false;
}

uint8_t StepperBank::coils(uint8_t joint) const {
  const Joint& j = joints_[joint];
  if (!j.energised) return 0;
  return kHalfStepSequence[static_cast<uint8_t>(j.pos_hs) & 7];
}

void StepperBank::port_values(uint8_t values[kPortCount]) const {
  for (uint8_t p = 0; p < kPortCount; ++p) values[p] = 0;
  for (uint8_t i = 0; i < kJointCount; ++i) {
    const CoilPins& pins = kCoilPins[i];
    uint8_t c = coils(i);
    // Two constant shifts instead of a variable one: the AVR shifts one bit per instruction.
    c = static_cast<uint8_t>(c << (pins.first_bit & 3));
    if (pins.first_bit & 4) c = static_cast<uint8_t>(c << 4);
    uint8_t& v = values[static_cast<uint8_t>(pins.port)];
    v = static_cast<uint8_t>(v | c);
  }
}

}  // namespace mega
}  // namespace gaitlab
