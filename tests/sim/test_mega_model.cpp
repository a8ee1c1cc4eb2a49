#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

#include "sim/mega/mega_model.hpp"

using gaitlab::sim::MegaModel;

namespace {

void run_s(MegaModel& m, double seconds) {
  const int n = static_cast<int>(std::lround(seconds / m.dt()));
  for (int i = 0; i < n; ++i) m.step();
}

// Steps until the move completes; a deadline keeps a stuck stepper from hanging the test.
double move_and_wait(MegaModel& m, const int16_t targets[MegaModel::kJoints]) {
  const double t0 = m.time_s();
  m.set_targets(targets);
  while (m.busy() && m.time_s() - t0 < 10.0) m.step();
  return m.time_s() - t0;
}

void mean_accel(MegaModel& m, int samples, double out[3]) {
  out[0] = out[1] = out[2] = 0.0;
  for (int i = 0; i < samples; ++i) {
    m.step();
    int16_t raw[3];
    m.accel_raw(raw);
    for (int k = 0; k < 3; ++k) out[k] += raw[k];
  }
  for (int k = 0; k < 3; ++k) out[k] /= samples;
}

constexpr double kRadPerStep = 2.0 * std::numbers::pi / 2048.0;

}  // namespace

TEST_CASE("the standing robot reads about +1 g on its up axis and about zero on the others") {
  MegaModel m;
  run_s(m, 0.5);
  double mean[3];
  mean_accel(m, 200, mean);
  const double lsb_per_g = m.params().accel.lsb_per_g;
  CHECK(mean[0] / lsb_per_g == Approx(1.0).margin(0.03));
  CHECK(std::abs(mean[1]) / lsb_per_g < 0.05);
  CHECK(std::abs(mean[2]) / lsb_per_g < 0.05);
  CHECK(m.tilt_rad() < 0.05);
}

TEST_CASE("a 10-step command turns the joint's hinge by 10/2048 of a turn") {
  for (int joint = 0; joint < MegaModel::kJoints; ++joint) {
    MegaModel m;
    const double before = m.joint_angle_rad(joint);
    int16_t targets[MegaModel::kJoints] = {0, 0, 0, 0, 0, 0};
    targets[joint] = 10;
    move_and_wait(m, targets);
    run_s(m, 0.1);
    int16_t pos[MegaModel::kJoints];
    m.positions(pos);
    CHECK(pos[joint] == 10);
    // Tolerance: a quarter of a full step (0.044 deg). The servo holds the hinge on the rotor's
    // angle with 0.5 N*m against loads of a few mN*m, so the residual is far below a half-step; a
    // wrong gear ratio (4096 vs 2048) or a missed step would be off by a full step or more.
    CHECK(m.joint_angle_rad(joint) - before == Approx(10 * kRadPerStep).margin(0.25 * kRadPerStep));
  }
}

TEST_CASE("the step rate limit holds: a 100-step move takes at least 100/rate seconds") {
  for (double rate : {250.0, 500.0}) {
    MegaModel m;
    m.set_step_rate(rate);
    const int16_t targets[MegaModel::kJoints] = {100, 0, 0, 0, 0, 0};
    const double took_s = move_and_wait(m, targets);
    CHECK(!m.busy());
    CHECK(took_s >= 100.0 / rate);
    // ...and the ramp is short: not more than 20 % plus the ramp time slower than the limit.
    CHECK(took_s <= 1.2 * 100.0 / rate + m.params().step_ramp_s);
  }
}

TEST_CASE("two models with the same seed give identical accel sequences and other seeds differ") {
  auto sequence = [](uint64_t seed) {
    MegaModel m({}, seed);
    std::vector<int16_t> out;
    const int16_t targets[MegaModel::kJoints] = {40, -60, 20, -40, 60, -20};
    m.set_targets(targets);
    for (int i = 0; i < 400; ++i) {
      m.step();
      int16_t raw[3];
      m.accel_raw(raw);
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
  MegaModel m;
  const int16_t level[MegaModel::kJoints] = {0, 0, 0, 0, 0, 0};
  move_and_wait(m, level);
  run_s(m, 0.5);
  const double pitch_level = m.pitch_rad();
  double accel_level[3];
  mean_accel(m, 100, accel_level);

  const int16_t asymmetric[MegaModel::kJoints] = {100, -200, 100, 0, 0, 0};
  move_and_wait(m, asymmetric);
  run_s(m, 0.5);
  double accel_bent[3];
  mean_accel(m, 100, accel_bent);
  // More than 0.5 deg of ground-truth tilt, and the accelerometer sees it on its forward axis
  // (>= 1.5 LSB mean shift, well above the 2 LSB / sqrt(100) noise of the mean).
  CHECK(std::abs(m.pitch_rad() - pitch_level) > 0.5 * std::numbers::pi / 180.0);
  CHECK(std::abs(accel_bent[2] - accel_level[2]) > 1.5);
}

TEST_CASE("release leaves the joints where they are") {
  MegaModel m;
  const int16_t pose[MegaModel::kJoints] = {60, -120, 60, -60, 120, -60};
  move_and_wait(m, pose);
  run_s(m, 0.2);
  double before[MegaModel::kJoints];
  for (int i = 0; i < MegaModel::kJoints; ++i) before[i] = m.joint_angle_rad(i);
  m.release();
  CHECK_FALSE(m.energised());
  run_s(m, 1.0);
  int16_t pos[MegaModel::kJoints];
  m.positions(pos);
  for (int i = 0; i < MegaModel::kJoints; ++i) {
    CHECK(pos[i] == pose[i]);
    CHECK(m.joint_angle_rad(i) == Approx(before[i]).margin(0.5 * kRadPerStep));
  }
}

TEST_CASE("targets beyond the soft limits are clamped") {
  MegaModel m;
  const int16_t far[MegaModel::kJoints] = {30000, 0, 0, 0, 0, -30000};
  m.set_targets(far);
  m.set_step_rate(1000);
  while (m.busy() && m.time_s() < 5.0) m.step();
  int16_t pos[MegaModel::kJoints];
  m.positions(pos);
  CHECK(pos[0] == MegaModel::kJointLimits[0].max_steps);
  CHECK(pos[5] == MegaModel::kJointLimits[5].min_steps);
}

TEST_CASE("a stepper reversed mid-move stops at the new target and counts every step") {
  gaitlab::sim::Stepper28byj48 s(500.0, 0.02);
  s.set_target(100);
  int32_t last = 0;
  bool monotonic = true;
  for (int i = 0; i < 100; ++i) {
    s.update(0.001);
    monotonic &= s.position_steps() >= last;
    last = s.position_steps();
  }
  CHECK(monotonic);
  CHECK(s.busy());
  CHECK(s.position_steps() > 0);
  s.set_target(-20);
  for (int i = 0; i < 2000 && s.busy(); ++i) s.update(0.001);
  CHECK_FALSE(s.busy());
  CHECK(s.position_steps() == -20);
  CHECK(s.position_half_steps() == -40);
  CHECK(s.angle_rad() == Approx(-20 * kRadPerStep));
  s.release();
  CHECK_FALSE(s.energised());
  s.update(0.001);
  CHECK(s.position_steps() == -20);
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
