#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <vector>

#include "firmware/mega/stepper_bank.hpp"

namespace mega = gaitlab::mega;
using mega::StepperBank;

namespace {

int sequence_index(uint8_t coils) {
  for (int i = 0; i < 8; ++i) {
    if (mega::kHalfStepSequence[i] == coils) return i;
  }
  return -1;
}

// Runs the bank until idle (or max_ticks), checking every coil change is one half-step of the
// sequence, and returns the tick at which each joint made its last step.
struct Run {
  std::vector<int> last_step_tick = std::vector<int>(mega::kJointCount, -1);
  std::vector<int> steps = std::vector<int>(mega::kJointCount, 0);
  int ticks = 0;
  bool valid_sequence = true;
  // Most steps any joint took within any window of kTickHz/10 ticks (0.1 s).
  int max_steps_per_window = 0;
};

Run run_until_idle(StepperBank& bank, int max_ticks = 100000) {
  Run run;
  std::vector<uint8_t> prev(mega::kJointCount);
  std::vector<std::vector<int>> step_ticks(mega::kJointCount);
  for (uint8_t j = 0; j < mega::kJointCount; ++j) prev[j] = bank.coils(j);
  while (run.ticks < max_ticks && bank.busy()) {
    bank.tick();
    ++run.ticks;
    for (uint8_t j = 0; j < mega::kJointCount; ++j) {
      const uint8_t c = bank.coils(j);
      if (c != prev[j] && c != 0 && prev[j] != 0) {
        const int d = (sequence_index(c) - sequence_index(prev[j]) + 8) % 8;
        if (sequence_index(c) < 0 || (d != 1 && d != 7)) run.valid_sequence = false;
        ++run.steps[j];
        run.last_step_tick[j] = run.ticks;
        step_ticks[j].push_back(run.ticks);
      }
      prev[j] = c;
    }
  }
  const int window = StepperBank::kTickHz / 10;
  for (const auto& t : step_ticks) {
    size_t lo = 0;
    for (size_t hi = 0; hi < t.size(); ++hi) {
      while (t[hi] - t[lo] >= window) ++lo;
      run.max_steps_per_window = std::max(run.max_steps_per_window, static_cast<int>(hi - lo + 1));
    }
  }
  return run;
}

}  // namespace

TEST_CASE("steppers reach their full-step targets through valid half-step sequences", "[mega][stepper]") {
  StepperBank bank;
  const int16_t targets[6] = {100, -50, 10, 0, -400, 256};
  bank.move(targets, 6, 0);
  REQUIRE(bank.busy());
  const Run run = run_until_idle(bank);
  REQUIRE_FALSE(bank.busy());
  REQUIRE(run.valid_sequence);
  int16_t pos[6];
  bank.read(pos, 6);
  for (int j = 0; j < 6; ++j) {
    REQUIRE(pos[j] == targets[j]);
    REQUIRE(run.steps[j] == 2 * std::abs(targets[j]));  // 2 half-steps per full step
  }
}

TEST_CASE("forward steps walk the sequence one way and backward steps the other", "[mega][stepper]") {
  StepperBank bank;
  bank.set_hold(true);  // keep coils on at the end so the final phase is visible
  const int16_t fwd[1] = {1};
  bank.move(fwd, 1, 0);
  run_until_idle(bank);
  REQUIRE(bank.position_half_steps(0) == 2);
  REQUIRE(bank.coils(0) == mega::kHalfStepSequence[2]);
  const int16_t back[1] = {-1};
  bank.move(back, 1, 0);
  run_until_idle(bank);
  REQUIRE(bank.position_half_steps(0) == -2);
  REQUIRE(bank.coils(0) == mega::kHalfStepSequence[6]);
}

TEST_CASE("step rate never exceeds the configured limit", "[mega][stepper]") {
  for (int32_t rate : {100, 500, 1000}) {
    StepperBank bank;
    REQUIRE(bank.set_rate_limit(rate));
    const int16_t targets[6] = {400, 400, 256, -400, -400, -256};
    bank.move(targets, 6, 0);
    const Run run = run_until_idle(bank);
    // Half-steps per 0.1 s window may not exceed 2 * rate / 10 (+1 for the window edge).
    INFO("rate " << rate);
    REQUIRE(run.max_steps_per_window <= 2 * rate / 10 + 1);
    // and it actually runs near the limit on a long move
    REQUIRE(run.max_steps_per_window >= 2 * rate / 10 - 2);
  }
}

TEST_CASE("steppers ramp up from the start speed instead of jumping to the limit", "[mega][stepper]") {
  StepperBank bank;
  const int16_t targets[1] = {400};
  bank.move(targets, 1, 0);
  bank.tick();
  const uint16_t first = bank.speed_half_steps_per_s(0);
  REQUIRE(first <= StepperBank::kStartHalfStepsPerS + StepperBank::kRampPerTick);
  for (int i = 0; i < 100; ++i) bank.tick();
  const uint16_t later = bank.speed_half_steps_per_s(0);
  REQUIRE(later > first);
  REQUIRE(later < bank.rate_limit_half_steps_per_s());
  // and it slows down again before the target
  uint16_t peak = 0, before_end = 0;
  while (bank.busy()) {
    peak = std::max(peak, bank.speed_half_steps_per_s(0));
    if (bank.speed_half_steps_per_s(0) != 0) before_end = bank.speed_half_steps_per_s(0);
    bank.tick();
  }
  REQUIRE(peak == bank.rate_limit_half_steps_per_s());
  REQUIRE(before_end < peak / 2);
}

TEST_CASE("coils are released when idle unless hold is on, and always on stop", "[mega][stepper]") {
  StepperBank bank;
  const int16_t targets[6] = {5, 5, 5, 5, 5, 5};
  bank.move(targets, 6, 0);
  bank.tick();
  for (uint8_t j = 0; j < 6; ++j) REQUIRE(bank.coils(j) != 0);
  run_until_idle(bank);
  bank.tick();
  for (uint8_t j = 0; j < 6; ++j) REQUIRE(bank.coils(j) == 0);

  bank.set_hold(true);
  const int16_t more[6] = {10, 10, 10, 10, 10, 10};
  bank.move(more, 6, 0);
  run_until_idle(bank);
  for (int i = 0; i < 10; ++i) bank.tick();
  for (uint8_t j = 0; j < 6; ++j) REQUIRE(bank.coils(j) != 0);

  const int16_t far[6] = {300, 300, 300, 300, 300, 300};
  bank.move(far, 6, 0);
  for (int i = 0; i < 200; ++i) bank.tick();
  REQUIRE(bank.busy());
  bank.stop();
  REQUIRE_FALSE(bank.busy());
  for (uint8_t j = 0; j < 6; ++j) REQUIRE(bank.coils(j) == 0);
  uint8_t ports[mega::kPortCount];
  bank.port_values(ports);
  for (uint8_t p : ports) REQUIRE(p == 0);
  // stop keeps the position where it stopped
  int16_t pos[6];
  bank.read(pos, 6);
  REQUIRE(pos[0] > 10);
  REQUIRE(pos[0] < 300);
}

TEST_CASE("a move with a duration makes all joints arrive together", "[mega][stepper]") {
  StepperBank bank;
  const int16_t targets[6] = {200, 100, 20, -150, 50, 5};
  const uint16_t duration_ms = 1000;
  bank.move(targets, 6, duration_ms);
  const Run run = run_until_idle(bank);
  int16_t pos[6];
  bank.read(pos, 6);
  const int expected_ticks = duration_ms * StepperBank::kTickHz / 1000;
  for (int j = 0; j < 6; ++j) {
    INFO("joint " << j);
    REQUIRE(pos[j] == targets[j]);
    REQUIRE(run.last_step_tick[j] > expected_ticks * 80 / 100);
    REQUIRE(run.last_step_tick[j] <= expected_ticks * 105 / 100);
  }
}

TEST_CASE("a target reversed mid-move turns back without overshooting", "[mega][stepper]") {
  StepperBank bank;
  const int16_t out[1] = {300};
  bank.move(out, 1, 0);
  for (int i = 0; i < 400; ++i) bank.tick();
  const int16_t mid = bank.position_half_steps(0);
  REQUIRE(mid > 0);
  const int16_t back[1] = {-10};
  bank.move(back, 1, 0);
  int16_t highest = mid;
  while (bank.busy()) {
    bank.tick();
    highest = std::max(highest, bank.position_half_steps(0));
  }
  REQUIRE(highest == mid);
  REQUIRE(bank.position_half_steps(0) == -20);
}

TEST_CASE("rate limit outside 1..2000 full steps per second is refused", "[mega][stepper]") {
  StepperBank bank;
  REQUIRE(bank.rate_limit_half_steps_per_s() == 2 * StepperBank::kDefaultRateFullStepsPerS);
  REQUIRE_FALSE(bank.set_rate_limit(0));
  REQUIRE_FALSE(bank.set_rate_limit(2001));
  REQUIRE(bank.rate_limit_half_steps_per_s() == 1000);
  REQUIRE(bank.set_rate_limit(2000));
  REQUIRE(bank.rate_limit_half_steps_per_s() == 4000);
}

TEST_CASE("coil nibbles land on the board's port bits", "[mega][stepper]") {
  StepperBank bank;
  bank.set_hold(true);
  const int16_t targets[6] = {0, 1, 0, 1, 0, 1};  // odd joints move to half-step 2
  bank.move(targets, 6, 0);
  run_until_idle(bank);
  uint8_t ports[mega::kPortCount];
  bank.port_values(ports);
  // Even joints never moved and were never energised; odd joints hold phase 2 (0x2 = IN2).
  const uint8_t phase2 = mega::kHalfStepSequence[2];
  REQUIRE(ports[static_cast<int>(mega::Port::A)] == (phase2 << 4));
  REQUIRE(ports[static_cast<int>(mega::Port::C)] == (phase2 << 4));
  REQUIRE(ports[static_cast<int>(mega::Port::L)] == (phase2 << 4));
  REQUIRE(StepperBank::coil_port_mask(mega::Port::A) == 0xFF);
  REQUIRE(StepperBank::coil_port_mask(mega::Port::B) == 0x00);
}

namespace {

// The cruise speed of a trapezoid over d half-steps in duration_ms, in double: what the in-ISR-lock
// move() computed before planning moved out of the critical section.
uint16_t closed_form_cruise(uint16_t d, uint16_t duration_ms, uint16_t limit) {
  const double a = StepperBank::kRampHalfStepsPerS2;
  const double t = duration_ms / 1000.0;
  const double disc = a * a * t * t - 4.0 * a * d;
  if (duration_ms == 0 || d == 0 || disc < 0) return limit;
  const double v = (a * t - std::sqrt(disc)) / 2.0;
  if (v >= limit) return limit;
  return v < 1.0 ? 1 : static_cast<uint16_t>(v + 0.5);
}

// Six joints mid-move at different speeds, one of them about to be reversed.
StepperBank moving_bank() {
  StepperBank bank;
  const int16_t first[6] = {300, -200, 100, 50, -300, 0};
  bank.move(first, 6, 0);
  for (int i = 0; i < 500; ++i) bank.tick();
  return bank;
}

constexpr int16_t kNextTargets[6] = {400, -250, -20, 50, -100, 150};

// A plan for kNextTargets as MegaHal::joints_move makes it: from a snapshot, outside the ISR lock.
struct Planned {
  int16_t from_hs[mega::kJointCount];
  StepperBank::MovePlan plan;
};
Planned plan_next(const StepperBank& bank, uint16_t duration_ms) {
  Planned p;
  bank.snapshot_positions(p.from_hs);
  p.plan = bank.plan(kNextTargets, 6, duration_ms, p.from_hs);
  return p;
}

}  // namespace

TEST_CASE("a plan published in one step is the move the critical section used to compute",
          "[mega][stepper]") {
  StepperBank reference = moving_bank();
  StepperBank split = moving_bank();
  const int16_t* targets = kNextTargets;
  const uint16_t duration_ms = 900;
  const Planned p = plan_next(split, duration_ms);
  const StepperBank::MovePlan& plan = p.plan;
  const int16_t* from_hs = p.from_hs;
  split.apply(plan);
  reference.move(targets, 6, duration_ms);

  for (uint8_t j = 0; j < 6; ++j) {
    INFO("joint " << int(j));
    const uint16_t d = static_cast<uint16_t>(std::abs(2 * targets[j] - from_hs[j]));
    CHECK(plan.target_hs[j] == 2 * targets[j]);
    // float on the board, double here: within one half-step per second.
    CHECK(std::abs(int(plan.cruise_hs[j]) -
                   int(closed_form_cruise(d, duration_ms, split.rate_limit_half_steps_per_s()))) <= 1);
    CHECK(split.target_half_steps(j) == reference.target_half_steps(j));
    CHECK(split.cruise_half_steps_per_s(j) == reference.cruise_half_steps_per_s(j));
    CHECK(split.speed_half_steps_per_s(j) == reference.speed_half_steps_per_s(j));
  }
  const Run a = run_until_idle(reference);
  const Run b = run_until_idle(split);
  CHECK(a.last_step_tick == b.last_step_tick);
  CHECK(a.steps == b.steps);
  CHECK(b.valid_sequence);
}

TEST_CASE("a plan published after the joints stepped on still lands on its targets in time",
          "[mega][stepper]") {
  StepperBank bank = moving_bank();
  const int16_t* targets = kNextTargets;
  const uint16_t duration_ms = 1000;
  const Planned p = plan_next(bank, duration_ms);
  const int16_t* from_hs = p.from_hs;
  // The step ISR keeps running while the main loop plans (about 0.8 ms on the AVR): 4 ticks = 1 ms.
  for (int i = 0; i < 4; ++i) bank.tick();
  bank.apply(p.plan);
  const Run run = run_until_idle(bank);
  CHECK(run.valid_sequence);
  int16_t pos[6];
  bank.read(pos, 6);
  const int expected_ticks = duration_ms * StepperBank::kTickHz / 1000;
  for (int j = 0; j < 6; ++j) {
    INFO("joint " << j);
    CHECK(pos[j] == targets[j]);
    if (run.last_step_tick[j] >= 0 && targets[j] * 2 != from_hs[j]) {
      CHECK(run.last_step_tick[j] <= expected_ticks * 105 / 100);
    }
  }
}
