#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "firmware/mega/board_pins.hpp"
#include "sim/emu/sim_hal.hpp"
#include "sim/mega/mega_model.hpp"

using gaitlab::sim::MegaModel;
using gaitlab::sim::MegaParams;

namespace {

// The model with the firmware's StepperBank driving its coils, as the emulator has it.
struct Rig {
  MegaModel model;
  gaitlab::sim::MegaSimHal hal{model};

  explicit Rig(uint64_t seed = 1, const MegaParams& params = {}) : model(params, seed) {}
  void move(const int16_t targets[MegaModel::kJoints], uint16_t duration_ms = 0) {
    hal.joints_move(targets, MegaModel::kJoints, duration_ms);
  }
  // Steps until the bank arrives; a deadline keeps a stuck stepper from hanging the test.
  double move_and_wait(const int16_t targets[MegaModel::kJoints]) {
    const double t0 = model.time_s();
    move(targets);
    while (hal.joints_busy() && model.time_s() - t0 < 10.0) hal.step_physics();
    return model.time_s() - t0;
  }
  void run_s(double seconds) {
    const int n = static_cast<int>(std::lround(seconds / model.dt()));
    for (int i = 0; i < n; ++i) hal.step_physics();
  }
  void positions(int16_t out[MegaModel::kJoints]) { hal.joints_read(out, MegaModel::kJoints); }
};

// Pushes of one size and one timing, so a test knows when each one holds (the sign stays drawn).
MegaParams fixed_pushes(double first_s, double ramp_s, double hold_s, double gap_s, double force_n) {
  MegaParams p;
  p.pushes.enabled = true;
  p.pushes.first_s = first_s;
  p.pushes.ramp_s = ramp_s;
  p.pushes.hold_min_s = p.pushes.hold_max_s = hold_s;
  p.pushes.gap_min_s = p.pushes.gap_max_s = gap_s;
  p.pushes.force_min_n = p.pushes.force_max_n = force_n;
  return p;
}

void mean_accel(Rig& r, int samples, double out[3]) {
  out[0] = out[1] = out[2] = 0.0;
  for (int i = 0; i < samples; ++i) {
    r.hal.step_physics();
    int16_t raw[3];
    r.model.accel_raw(raw);
    for (int k = 0; k < 3; ++k) out[k] += raw[k];
  }
  for (int k = 0; k < 3; ++k) out[k] /= samples;
}

constexpr double kRadPerStep = 2.0 * std::numbers::pi / 2048.0;

}  // namespace

TEST_CASE("the standing robot reads about +1 g on its up axis and about zero on the others") {
  Rig r;
  r.run_s(0.5);
  double mean[3];
  mean_accel(r, 200, mean);
  const double lsb_per_g = r.model.params().accel.lsb_per_g;
  CHECK(mean[0] / lsb_per_g == Approx(1.0).margin(0.03));
  CHECK(std::abs(mean[1]) / lsb_per_g < 0.05);
  CHECK(std::abs(mean[2]) / lsb_per_g < 0.05);
  CHECK(r.model.tilt_rad() < 0.05);
}

TEST_CASE("a 10-step command turns the joint's hinge by 10/2048 of a turn") {
  for (int joint = 0; joint < MegaModel::kJoints; ++joint) {
    Rig r;
    const double before = r.model.joint_angle_rad(joint);
    int16_t targets[MegaModel::kJoints] = {0, 0, 0, 0, 0, 0};
    targets[joint] = 10;
    r.move_and_wait(targets);
    r.run_s(0.1);
    int16_t pos[MegaModel::kJoints];
    r.positions(pos);
    CHECK(pos[joint] == 10);
    CHECK(r.model.rotor_half_steps(joint) == 20);
    // Tolerance: a quarter of a full step (0.044 deg). The servo holds the hinge on the rotor's
    // angle against loads of a few mN*m (the coils are off by now: the gearbox's friction holds
    // it), so the residual is far below a half-step; a wrong gear ratio (4096 vs 2048) or a
    // missed step would be off by a full step or more.
    CHECK(r.model.joint_angle_rad(joint) - before == Approx(10 * kRadPerStep).margin(0.25 * kRadPerStep));
  }
}

TEST_CASE("the hinge follows the rotor while stepping and is on it soon after the last step") {
  // Hung clear of its disc: a bending knee tips the toe down onto it, and then the rated 34 mN*m
  // lifts the robot's weight no faster than the servo allows (the drive train is what is tested).
  MegaParams clear;
  clear.foot_clearance_m = 0.05;
  Rig r(1, clear);
  const int16_t targets[MegaModel::kJoints] = {0, 100, 0, 0, 0, 0};
  r.move(targets);
  double worst_lag_rad = 0.0;
  while (r.hal.joints_busy()) {
    r.hal.step_physics();
    const double rotor = r.model.rotor_half_steps(1) * kRadPerStep / 2.0;
    worst_lag_rad = std::max(worst_lag_rad, std::abs(rotor - r.model.joint_angle_rad(1)));
  }
  // 1000 half-steps/s through a 300 /s servo: about 3.3 half-steps behind at cruise.
  CHECK(worst_lag_rad < 5 * kRadPerStep / 2.0);
  r.run_s(0.01);
  CHECK(r.model.joint_angle_rad(1) == Approx(100 * kRadPerStep).margin(0.25 * kRadPerStep));
}

TEST_CASE("two models with the same seed give identical accel sequences and other seeds differ") {
  auto sequence = [](uint64_t seed) {
    Rig r(seed);
    std::vector<int16_t> out;
    const int16_t targets[MegaModel::kJoints] = {40, -60, 20, -40, 60, -20};
    r.move(targets);
    for (int i = 0; i < 400; ++i) {
      r.hal.step_physics();
      int16_t raw[3];
      r.model.accel_raw(raw);
      out.insert(out.end(), raw, raw + 3);
    }
    return out;
  };
  MegaModel interleaved({}, 7);  // another live model must not disturb the sequence
  const auto a = sequence(3);
  interleaved.step();
  const auto b = sequence(3);
  const auto c = sequence(4);
  CHECK(a == b);
  CHECK(a != c);
}

TEST_CASE("asymmetric leg poses tilt the body measurably") {
  Rig r;
  r.run_s(0.5);
  const double pitch_level = r.model.pitch_rad();
  double accel_level[3];
  mean_accel(r, 100, accel_level);

  const int16_t asymmetric[MegaModel::kJoints] = {100, -200, 100, 0, 0, 0};
  r.move_and_wait(asymmetric);
  r.run_s(0.5);
  double accel_bent[3];
  mean_accel(r, 100, accel_bent);
  // More than 0.5 deg of ground-truth tilt, and the accelerometer sees it on its forward axis
  // (>= 1.5 LSB mean shift, well above the 2 LSB / sqrt(100) noise of the mean).
  CHECK(std::abs(r.model.pitch_rad() - pitch_level) > 0.5 * std::numbers::pi / 180.0);
  CHECK(std::abs(accel_bent[2] - accel_level[2]) > 1.5);
}

TEST_CASE("the firmware releases idle coils and the released joints stay where they are") {
  Rig r;
  const int16_t pose[MegaModel::kJoints] = {60, -120, 60, -60, 120, -60};
  r.move_and_wait(pose);
  CHECK(r.model.energised());  // the bank releases them on its next tick, not on arrival
  r.run_s(0.2);
  CHECK_FALSE(r.model.energised());
  double before[MegaModel::kJoints];
  for (int i = 0; i < MegaModel::kJoints; ++i) before[i] = r.model.joint_angle_rad(i);
  r.run_s(1.0);
  int16_t pos[MegaModel::kJoints];
  r.positions(pos);
  for (int i = 0; i < MegaModel::kJoints; ++i) {
    CHECK(pos[i] == pose[i]);
    CHECK(r.model.rotor_half_steps(i) == 2 * pose[i]);
    CHECK(r.model.joint_angle_rad(i) == Approx(before[i]).margin(0.5 * kRadPerStep));
  }
}

TEST_CASE("with HOLD_COILS on the coils stay energised after a move, and stop releases them") {
  Rig r;
  REQUIRE(r.hal.apply_config(gaitlab::proto::ConfigKey::HoldCoils, 1));
  const int16_t pose[MegaModel::kJoints] = {20, 0, 0, 0, 0, 0};
  r.move_and_wait(pose);
  r.run_s(0.2);
  CHECK(r.model.energised());
  r.hal.joints_stop();
  CHECK_FALSE(r.model.energised());  // at once, not at the next tick
}

TEST_CASE("a rotor counts every half-step its coils walk, either way, and nothing else") {
  gaitlab::sim::Stepper28byj48 s;
  const uint8_t* seq = gaitlab::mega::kHalfStepSequence;
  uint64_t t = 0;
  for (int i = 1; i <= 20; ++i) REQUIRE(s.drive(seq[i % 8], ++t));
  CHECK(s.half_steps() == 20);
  CHECK(s.energised());
  CHECK(s.moving(t));
  CHECK_FALSE(s.moving(t + gaitlab::sim::Stepper28byj48::kMovingWindowSteps));
  for (int i = 19; i >= -20; --i) REQUIRE(s.drive(seq[((i % 8) + 8) % 8], ++t));
  CHECK(s.half_steps() == -20);
  CHECK(s.angle_rad() == Approx(-10 * kRadPerStep));
  REQUIRE(s.drive(0, ++t));
  CHECK_FALSE(s.energised());
  CHECK_FALSE(s.moving(t));
  REQUIRE(s.drive(seq[4], ++t));  // re-energised at the phase it was released on
  CHECK(s.half_steps() == -20);
  CHECK_FALSE(s.drive(0x5, ++t));  // IN1 + IN3: two opposite coils, no half step
  CHECK(s.half_steps() == -20);
}

TEST_CASE("the accelerometer clips to its 13-bit range") {
  gaitlab::sim::Adxl345Params p;
  p.noise_lsb = 0.0;
  gaitlab::sim::Adxl345Model a(p, 1);
  const double huge[3] = {100.0 * 9.81, -100.0 * 9.81, 0.5 * 9.81};
  a.reset(huge);
  int16_t raw[3];
  a.read_raw(raw, 0);
  CHECK(raw[0] == gaitlab::sim::Adxl345Model::kRawMax);
  CHECK(raw[1] == gaitlab::sim::Adxl345Model::kRawMin);
  CHECK(raw[2] == 128);
}

TEST_CASE("the discs stay side by side under the feet while the robot stands") {
  // Built overlapping, the discs were once shot a metre away while the model settled.
  Rig r;
  r.run_s(2.0);
  const MegaParams p;
  for (int side = 0; side < 2; ++side) {
    double c[3];
    r.model.disc_centre_m(side, c);
    INFO("disc " << side << " at " << c[0] << ", " << c[1] << ", " << c[2]);
    CHECK(std::abs(c[0]) < 0.003);
    CHECK(std::abs(c[1] - (side == 0 ? p.disc_offset_y_m : -p.disc_offset_y_m)) < 0.003);
    CHECK(c[2] == Approx(0.5 * p.disc_height_m).margin(0.002));
  }
}

TEST_CASE("a push tilts the hanging robot away from it while it lasts, and it hangs level again after") {
  MegaModel m(fixed_pushes(0.2, 0.3, 2.0, 100.0, 3.0), 1);  // one push in this test
  const double level = m.pitch_rad();
  double push = 0.0;
  for (int i = 0; i < 2400; ++i) {  // to the end of the hold
    m.step();
    if (m.push_n() != 0.0) push = m.push_n();
  }
  REQUIRE(std::abs(push) == Approx(3.0));
  CHECK(std::abs(m.push_n()) == Approx(3.0));
  // A forward push (+x) below the support swings the body's bottom forward: negative pitch.
  const double pushed = m.pitch_rad() - level;
  CHECK(pushed * push < 0);
  CHECK(std::abs(pushed) > 3.0 * std::numbers::pi / 180.0);
  for (int i = 0; i < 3000; ++i) m.step();
  CHECK(m.push_n() == 0.0);
  CHECK(std::abs(m.pitch_rad() - level) < 1.5 * std::numbers::pi / 180.0);
}

TEST_CASE("a push follows the body's heading: after the body has turned on its support it still pitches, not rolls") {
  MegaModel m(fixed_pushes(2.0, 0.5, 3.0, 2.0, 2.0), 7);  // pushes start at 2, 8, 14 s
  // For 11 s one hip at a time, 20 steps, out and back, while the first pushes last: uneven moves
  // under a push turn the body about the ball joint.
  int hips[2] = {0, 0};
  auto run_to = [&](double t_s) {
    while (m.time_s() < t_s) {
      if (m.time_s() < 11.0 && m.step_count() % 70 == 0) {
        const uint64_t move = m.step_count() / 70;
        hips[move % 2] += (move / 2) % 8 < 4 ? 20 : -20;
      }
      m.set_coil_state(0, 2 * hips[0], true);
      m.set_coil_state(3, 2 * hips[1], true);
      m.step();
    }
  };
  run_to(13.5);  // still since 11 s, between pushes
  const double turned = m.yaw_rad();
  INFO("yaw " << turned * 180.0 / std::numbers::pi << " deg");
  REQUIRE(std::abs(turned) > 0.5 * std::numbers::pi / 180.0);
  REQUIRE(m.push_n() == 0.0);
  const double level_roll = m.roll_rad(), level_pitch = m.pitch_rad();
  run_to(16.5);  // into the third push's hold
  REQUIRE(std::abs(m.push_n()) == Approx(2.0));
  INFO("pitch " << (m.pitch_rad() - level_pitch) * 180.0 / std::numbers::pi << " roll "
                << (m.roll_rad() - level_roll) * 180.0 / std::numbers::pi << " deg");
  CHECK(std::abs(m.pitch_rad() - level_pitch) > 4.0 * std::numbers::pi / 180.0);
  // Along world x, the push would roll it by about pitch * sin(yaw).
  CHECK(std::abs(m.roll_rad() - level_roll) < 0.03 * std::numbers::pi / 180.0);
}
