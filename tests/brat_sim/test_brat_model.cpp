#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <thread>
#include <vector>

#include "sim/brat/brat_model.hpp"

using gaitlab::sim::BratConfig;
using gaitlab::sim::BratModel;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Both legs in a crouch that keeps the feet flat: thigh forward a, shank back a (knee 2a), ankle a.
std::array<double, 6> crouch(double hip_rad) {
  return {hip_rad, 2 * hip_rad, hip_rad, hip_rad, 2 * hip_rad, hip_rad};
}

int steps_for(const BratModel& m, double seconds) { return static_cast<int>(std::lround(seconds / m.dt_s())); }

struct Sample {
  gaitlab::sim::BratTruth truth;
  std::array<double, 6> angles;
  std::array<double, 3> accel;
  std::array<double, 3> gyro;
};

// A varying command so that the determinism tests exercise contacts, motors and stops.
std::vector<Sample> run_pattern(uint64_t seed, int steps) {
  BratModel m({}, seed);
  std::vector<Sample> out;
  for (int i = 0; i < steps; ++i) {
    const double phase = 2 * kPi * m.time_s();
    m.set_targets({0.3 * std::sin(phase), 0.5 + 0.4 * std::sin(phase), 0.2 * std::cos(phase), -0.3 * std::sin(phase),
                   0.6, 0.3 * std::sin(2 * phase)});
    m.step();
    out.push_back({m.truth(), m.joint_angles(), m.accel_g(), m.gyro_dps()});
  }
  return out;
}

bool same(const Sample& a, const Sample& b) {
  const auto& p = a.truth;
  const auto& q = b.truth;
  return p.x == q.x && p.y == q.y && p.z == q.z && p.roll == q.roll && p.pitch == q.pitch && p.yaw == q.yaw &&
         p.fallen == q.fallen && a.angles == b.angles && a.accel == b.accel && a.gyro == b.gyro;
}

// Time for joint `joint` to come within 10 % of `target`, or a negative number if it never does.
double time_to_reach(BratModel& m, int joint, double target, double limit_s, double* max_rate_rad_s) {
  double prev = m.joint_angles()[static_cast<size_t>(joint)];
  *max_rate_rad_s = 0.0;
  double reached = -1.0;
  for (int i = 0; i < steps_for(m, limit_s); ++i) {
    m.step();
    const double a = m.joint_angles()[static_cast<size_t>(joint)];
    *max_rate_rad_s = std::max(*max_rate_rad_s, std::fabs(a - prev) / m.dt_s());
    prev = a;
    if (reached < 0 && std::fabs(a - target) <= 0.1 * std::fabs(target)) reached = m.time_s();
  }
  return reached;
}

}  // namespace

TEST_CASE("standing with zero targets for 2 s the robot stays up and its accelerometer reads 1 g up",
          "[brat_sim]") {
  BratModel m({}, 7);
  const auto start = m.truth();
  REQUIRE_FALSE(start.fallen);
  REQUIRE(start.z == Approx(BratModel::standing_height_m()).margin(1e-9));
  double sum[3] = {0, 0, 0};
  const int n = steps_for(m, 2.0);
  for (int i = 0; i < n; ++i) {
    m.step();
    const auto a = m.accel_g();
    for (int k = 0; k < 3; ++k) sum[k] += a[static_cast<size_t>(k)];
    REQUIRE_FALSE(m.truth().fallen);
  }
  CHECK(sum[0] / n == Approx(0.0).margin(0.05));
  CHECK(sum[1] / n == Approx(0.0).margin(0.05));
  CHECK(sum[2] / n == Approx(1.0).margin(0.05));
  const auto end = m.truth();
  CHECK(m.time_s() == Approx(2.0));
  CHECK(std::fabs(end.x - start.x) < 1e-3);
  CHECK(std::fabs(end.distance) < 1e-3);
  CHECK(end.z == Approx(BratModel::standing_height_m()).margin(2e-3));  // the contacts sink a little at most
  CHECK(std::fabs(end.pitch) < 0.01);
  for (double g : m.gyro_dps()) CHECK(std::fabs(g) < 1.0);
}

TEST_CASE("the accelerometer noise has the configured spread and the seed chooses it", "[brat_sim]") {
  BratConfig c;
  c.accel_noise_g = 0.02;
  BratModel m(c, 3);
  double sum = 0, sum2 = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const double x = m.accel_g()[0];  // at rest before the first step: the signal is exactly 0 g on x
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / n;
  CHECK(mean == Approx(0.0).margin(0.002));
  CHECK(std::sqrt(sum2 / n - mean * mean) == Approx(0.02).epsilon(0.1));

  BratModel same_seed(c, 3), other_seed(c, 4);
  const auto a = same_seed.accel_g();
  CHECK(a == BratModel(c, 3).accel_g());
  CHECK(a != other_seed.accel_g());
}

TEST_CASE("a knee commanded to 0.5 rad gets there within 10 % no faster than 4.36 rad/s allows", "[brat_sim]") {
  BratModel m({}, 1);
  m.set_targets(crouch(0.25));
  double max_rate = 0.0;
  const double t = time_to_reach(m, 1, 0.5, 0.6, &max_rate);
  const double speed_limited_s = 0.45 / 4.36;  // 0.9 * 0.5 rad at the HS-645's 4.8 V speed
  REQUIRE(t > 0);
  CHECK(t >= speed_limited_s - m.dt_s());
  CHECK(t <= speed_limited_s + 0.06);
  CHECK(max_rate <= 4.36 * 1.02);
  CHECK(max_rate >= 4.36 * 0.9);  // the move is speed limited, not gain limited
  const auto angles = m.joint_angles();
  CHECK(angles[1] == Approx(0.5).margin(0.01));
  CHECK(angles[4] == Approx(0.5).margin(0.01));
  CHECK_FALSE(m.truth().fallen);

  // The speed is a parameter, not a constant: a servo at half the speed takes much longer and never
  // turns faster than its own limit.
  BratConfig slow;
  slow.servo_speed_rad_s = 2.18;
  BratModel s(slow, 1);
  s.set_targets(crouch(0.25));
  double slow_rate = 0.0;
  const double t_slow = time_to_reach(s, 1, 0.5, 0.6, &slow_rate);
  REQUIRE(t_slow > 0);
  CHECK(t_slow >= 0.45 / 2.18 - s.dt_s());
  CHECK(t_slow > 1.6 * t);
  CHECK(slow_rate <= 2.18 * 1.02);
}

TEST_CASE("a step settles without overshoot", "[brat_sim]") {
  BratModel m({}, 1);
  m.set_targets(crouch(0.25));
  double peak = 0.0;
  for (int i = 0; i < steps_for(m, 1.0); ++i) {
    m.step();
    peak = std::max(peak, m.joint_angles()[1]);
  }
  CHECK(peak <= 0.5 * 1.05);
  CHECK(m.joint_angles()[1] == Approx(0.5).margin(0.005));
}

TEST_CASE("full-torque servos hold a deep crouch and weak ones let the robot collapse", "[brat_sim]") {
  const double hip = 0.4;
  // Feet flat, torso upright: the torso drops by the legs' lost height.
  const double expected_z = BratModel::standing_height_m() - 0.11 * (1 - std::cos(hip));

  BratModel strong({}, 1);
  strong.set_targets(crouch(hip));
  for (int i = 0; i < steps_for(strong, 2.0); ++i) strong.step();
  CHECK_FALSE(strong.truth().fallen);
  CHECK(strong.truth().z == Approx(expected_z).margin(3e-3));

  BratConfig weak_config;
  weak_config.servo_torque_nm = 0.01;
  BratModel weak(weak_config, 1);
  weak.set_targets(crouch(hip));
  bool fell = false;
  for (int i = 0; i < steps_for(weak, 2.0); ++i) {
    weak.step();
    fell = fell || weak.truth().fallen;
  }
  CHECK(fell);
  CHECK(weak.truth().z < 0.5 * expected_z);
}

TEST_CASE("legs swung forward make the robot fall backwards and truth reports the fall", "[brat_sim]") {
  BratModel m({}, 1);
  m.set_targets({80 * kDeg, 0, -80 * kDeg, 80 * kDeg, 0, -80 * kDeg});
  double fell_at = -1.0;
  double pitch_from_gyro = 0.0;
  double max_pitch_error = 0.0;
  for (int i = 0; i < steps_for(m, 2.0); ++i) {
    m.step();
    const auto t = m.truth();
    if (fell_at < 0) {
      // Until it lands the fall is planar, so the body-y rate integrates to the ZYX pitch.
      pitch_from_gyro += m.gyro_dps()[1] * kDeg * m.dt_s();
      max_pitch_error = std::max(max_pitch_error, std::fabs(pitch_from_gyro - t.pitch));
    }
    if (t.fallen && fell_at < 0) fell_at = t.sim_time_s;
  }
  REQUIRE(fell_at > 0);
  CHECK(fell_at < 1.0);
  CHECK(max_pitch_error < 0.02);
  const auto t = m.truth();
  CHECK(t.fallen);
  CHECK(t.x < -0.05);  // backwards: the feet went forward
  CHECK(t.distance == t.x);
  CHECK(t.pitch < -0.2);  // nose up
  CHECK(std::fabs(t.roll) < 0.01);
  CHECK(std::fabs(t.yaw) < 0.01);

  // Lying still, the accelerometer sees gravity through the tilted torso: (-sin pitch, 0, cos pitch).
  double ax = 0, az = 0;
  const int n = 200;
  for (int i = 0; i < n; ++i) {
    m.step();
    const auto a = m.accel_g();
    ax += a[0] / n;
    az += a[2] / n;
  }
  CHECK(ax == Approx(-std::sin(m.truth().pitch)).margin(0.02));
  CHECK(az == Approx(std::cos(m.truth().pitch)).margin(0.02));
}

TEST_CASE("reset puts a fallen robot back on its feet at rest", "[brat_sim]") {
  BratModel m({}, 1);
  m.set_targets({80 * kDeg, 0, -80 * kDeg, 80 * kDeg, 0, -80 * kDeg});
  for (int i = 0; i < steps_for(m, 1.0); ++i) m.step();
  REQUIRE(m.truth().fallen);
  m.reset(2);
  const auto t = m.truth();
  CHECK_FALSE(t.fallen);
  CHECK(m.time_s() == 0.0);
  CHECK(t.distance == 0.0);
  CHECK(t.z == Approx(BratModel::standing_height_m()).margin(1e-9));
  CHECK(m.targets() == std::array<double, 6>{});
  for (double a : m.joint_angles()) CHECK(a == Approx(0.0).margin(1e-9));
  for (int i = 0; i < steps_for(m, 0.5); ++i) m.step();
  CHECK_FALSE(m.truth().fallen);
}

TEST_CASE("joint stops hold collapsing legs at 90 degrees and targets are clamped to them", "[brat_sim]") {
  BratConfig weak_config;
  weak_config.servo_torque_nm = 0.01;
  BratModel m(weak_config, 1);
  m.set_targets(crouch(0.4));
  double max_abs = 0.0;
  for (int i = 0; i < steps_for(m, 2.0); ++i) {
    m.step();
    for (double a : m.joint_angles()) max_abs = std::max(max_abs, std::fabs(a));
  }
  CHECK(max_abs > kPi / 2 - 0.05);  // the collapse drives joints into the stops...
  // ...and the stops hold them there: a stop engages once a step has crossed it, so a joint hitting
  // it at ~15 rad/s overshoots by up to one step's travel (0.03 rad at 2 ms) before it is pushed back.
  CHECK(max_abs < kPi / 2 + 0.05);
  for (double a : m.joint_angles()) CHECK(std::fabs(a) < kPi / 2 + 0.01);

  m.set_targets({2.0, -2.0, 1.0, 3.0, -3.0, 0.0});
  const auto t = m.targets();
  CHECK(t[0] == kPi / 2);
  CHECK(t[1] == -kPi / 2);
  CHECK(t[2] == 1.0);
  CHECK(t[3] == kPi / 2);
  CHECK(t[4] == -kPi / 2);
}

TEST_CASE("pulse widths map linearly to angles and back", "[brat_sim]") {
  CHECK(BratModel::pulse_to_rad(1500) == 0.0);
  CHECK(BratModel::pulse_to_rad(2500) == Approx(kPi / 2));
  CHECK(BratModel::pulse_to_rad(500) == Approx(-kPi / 2));
  CHECK(BratModel::pulse_to_rad(2000) == Approx(kPi / 4));
  CHECK(BratModel::rad_to_pulse(0.0) == 1500.0);
  CHECK(BratModel::rad_to_pulse(-kPi / 2) == Approx(500.0));
  for (double us = 500; us <= 2500; us += 12.5) CHECK(BratModel::rad_to_pulse(BratModel::pulse_to_rad(us)) == Approx(us));
}

TEST_CASE("the same seed and targets give a bit-identical run and the seed changes only the noise", "[brat_sim]") {
  const int steps = 1500;
  const auto a = run_pattern(11, steps);
  const auto b = run_pattern(11, steps);
  const auto c = run_pattern(12, steps);
  int differing = 0, noise_differing = 0, physics_differing = 0;
  for (int i = 0; i < steps; ++i) {
    const auto k = static_cast<size_t>(i);
    if (!same(a[k], b[k])) ++differing;
    if (a[k].accel != c[k].accel) ++noise_differing;
    if (a[k].truth.x != c[k].truth.x || a[k].angles != c[k].angles) ++physics_differing;
  }
  CHECK(differing == 0);
  CHECK(noise_differing == steps);
  CHECK(physics_differing == 0);
  // The pattern really moves the robot, so the comparison is not between two still poses.
  CHECK(std::fabs(a.back().angles[1] - a.front().angles[1]) + std::fabs(a.back().truth.x) > 1e-3);
}

TEST_CASE("models stepped on two threads at once give the same runs as one after the other", "[brat_sim]") {
  const int steps = 500;
  const auto serial_a = run_pattern(5, steps);
  const auto serial_b = run_pattern(6, steps);
  std::vector<Sample> par_a, par_b;
  std::thread ta([&] { par_a = run_pattern(5, steps); });
  std::thread tb([&] { par_b = run_pattern(6, steps); });
  ta.join();
  tb.join();
  REQUIRE(par_a.size() == serial_a.size());
  REQUIRE(par_b.size() == serial_b.size());
  int differing = 0;
  for (size_t i = 0; i < serial_a.size(); ++i) {
    if (!same(serial_a[i], par_a[i])) ++differing;
    if (!same(serial_b[i], par_b[i])) ++differing;
  }
  CHECK(differing == 0);
}
