// sim/humanoid: the URDF loader's conventions and errors, and the ODE model built from a
// description (tests/humanoid/toy_urdf.hpp's small robot): joint signs, standing, a push that
// tips it over and one that does not, the ankle sensors' ZMP against the contacts' own centre of
// pressure, and replay on threads.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <deque>
#include <thread>

#include "sim/humanoid/humanoid_model.hpp"
#include "tests/humanoid/toy_urdf.hpp"

using gaitlab::sim::DescriptionError;
using gaitlab::sim::HumanoidDescription;
using gaitlab::sim::HumanoidModel;
using gaitlab::sim::JointVector;
using gaitlab::test::toy_urdf;
using gaitlab::test::ToyUrdfOptions;
namespace sim = gaitlab::sim;

namespace {

HumanoidDescription toy() { return HumanoidDescription::from_urdf(toy_urdf()); }

// The toy's links between joints weigh 0.3-0.5 kg with 0.001 kg m^2: HUBO's stiff default servos
// would be unstable on them (explicit PD: kd dt must stay well below the moved inertia).
sim::HumanoidConfig toy_servos() {
  sim::HumanoidConfig c;
  c.gains = {{{1500, 15}, {3000, 30}, {3000, 30}, {3000, 30}, {1500, 8}, {1500, 8}}};
  return c;
}

size_t index(int side, int joint) { return static_cast<size_t>(sim::kLegJoints * side + joint); }

// Runs the model for `seconds` holding its targets; returns the lowest torso height seen.
double hold(HumanoidModel& model, double seconds) {
  double lowest = model.torso_pose().translation().z();
  const int ticks = static_cast<int>(std::lround(seconds / model.config().dt));
  for (int t = 0; t < ticks; ++t) {
    model.step();
    lowest = std::min(lowest, model.torso_pose().translation().z());
  }
  return lowest;
}

}  // namespace

TEST_CASE("a description loads the legs in order and lumps fixed links into their parent", "[humanoid]") {
  const HumanoidDescription d = toy();
  CHECK(d.robot_name == "toy");
  CHECK(d.joint(0, sim::kKnee).name == "l_knee");
  CHECK(d.joint(1, sim::kAnkleRoll).name == "r_ankle_roll");
  CHECK(d.link(1, sim::kHipPitch).name == "r_thigh");
  CHECK(d.joint(0, sim::kHipYaw).origin.isApprox(Eigen::Vector3d(0, 0.09, -0.2)));
  CHECK(d.joint(1, sim::kHipYaw).origin.y() == Approx(-0.09));
  CHECK(d.joint(0, sim::kKnee).upper == Approx(2.3));
  CHECK(d.joint(0, sim::kKnee).effort == Approx(200));
  // The head (3 kg at z 0.4) joins the torso (20 kg at z 0.1): 23 kg at z 0.1391.
  CHECK(d.torso.mass == Approx(23.0));
  CHECK(d.torso.com.z() == Approx((20 * 0.1 + 3 * 0.4) / 23));
  // Parallel axis: 0.5 + 0.02 + 20 (0.0391)^2 + 3 (0.2609)^2 about x.
  const double dz1 = 0.1 - d.torso.com.z(), dz2 = 0.4 - d.torso.com.z();
  CHECK(d.torso.inertia(0, 0) == Approx(0.5 + 0.02 + 20 * dz1 * dz1 + 3 * dz2 * dz2));
  CHECK(d.torso.inertia(2, 2) == Approx(0.32));
  CHECK(d.total_mass() == Approx(23 + 2 * (0.5 + 0.5 + 5 + 3 + 0.3 + 1.5)));
  REQUIRE(d.link(0, sim::kAnkleRoll).boxes.size() == 1);
  CHECK(d.link(0, sim::kAnkleRoll).boxes[0].size.isApprox(Eigen::Vector3d(0.22, 0.12, 0.03)));
}

TEST_CASE("a description that breaks a convention is refused, naming the element", "[humanoid]") {
  auto refused = [](const ToyUrdfOptions& o, const std::string& says) {
    INFO("expected: " << says);
    REQUIRE_THROWS_AS(HumanoidDescription::from_urdf(toy_urdf(o)), DescriptionError);
    REQUIRE_THROWS_WITH(HumanoidDescription::from_urdf(toy_urdf(o)), Catch::Contains(says));
  };
  ToyUrdfOptions o;
  o.root = "base_link";
  refused(o, "root link must be named torso, not base_link");
  o = {};
  o.knee_axis = "1 0 0";
  refused(o, "joint l_knee: axis 1 0 0 must be 0 1 0");
  o = {};
  o.hip_pitch_origin = "0.01 0 0";
  refused(o, "joint l_hip_pitch: origin xyz 0.01 0 0 must be 0 0 0");
  o = {};
  o.knee_origin = "0.02 0 -0.3";
  refused(o, "joint l_knee: origin xyz 0.02 0 -0.3 must be 0 0 -length");
  o = {};
  o.foot_geometry = "<cylinder radius=\"0.05\" length=\"0.2\"/>";
  refused(o, "link l_foot: collision geometry must be a box");
  o = {};
  o.knee_limit = "lower=\"1\" upper=\"0.5\" effort=\"200\" velocity=\"6\"";
  refused(o, "joint l_knee: limit lower 1.000000 is not below upper 0.500000");
  o = {};
  o.knee_limit = "lower=\"0\" upper=\"2\" effort=\"0\" velocity=\"6\"";
  refused(o, "joint l_knee: limit effort 0.000000 must be > 0");
  o = {};
  o.shank_mass = 0.0;
  refused(o, "link l_shank: mass 0.000000 must be > 0");
  o = {};
  o.moving_arm = true;
  refused(o, "joint l_shoulder moves but is not one of the twelve leg joints");
  REQUIRE_THROWS_WITH(HumanoidDescription::from_urdf("<robot name=\"x\"><link name=\"torso\"/>"),
                      Catch::Contains("does not parse"));
  REQUIRE_THROWS_WITH(HumanoidDescription::from_urdf_file("/nonexistent/robot.urdf"),
                      Catch::Contains("cannot read robot description /nonexistent/robot.urdf"));
}

TEST_CASE("joint angles follow README.md's signs and reset places the links by forward kinematics", "[humanoid]") {
  HumanoidModel model(toy());
  JointVector q{};
  q[index(0, sim::kHipPitch)] = -0.4;
  q[index(0, sim::kKnee)] = 0.8;
  q[index(0, sim::kAnklePitch)] = -0.4;
  q[index(1, sim::kHipRoll)] = 0.1;
  q[index(1, sim::kAnkleRoll)] = -0.1;
  model.reset(q);
  const JointVector measured = model.joint_angles();
  for (size_t k = 0; k < q.size(); ++k) CHECK(measured[k] == Approx(q[k]).margin(1e-9));
  // +knee folds the shank backwards: the left ankle ends up behind the left knee.
  const Eigen::Vector3d knee = model.link_pose(0, sim::kKnee).translation();
  const Eigen::Vector3d ankle = model.link_pose(0, sim::kAnklePitch).translation();
  CHECK(ankle.x() < knee.x() - 0.1);
  // Hip pitch -0.4, knee 0.8, ankle -0.4: the sole stays level.
  CHECK(model.sole_pose(0).linear().isApprox(Eigen::Matrix3d::Identity(), 1e-9));
  // +hip_roll swings the right leg outwards... to the left, i.e. towards the body's middle.
  CHECK(model.link_pose(1, sim::kAnklePitch).translation().y() > -0.09 + 0.05);
  // The lowest corner starts 1 mm above the ground.
  const double sole_z = std::min(model.sole_pose(0).translation().z(), model.sole_pose(1).translation().z());
  CHECK(sole_z == Approx(0.001).margin(1e-9));
}

TEST_CASE("a standing humanoid stays up for 10 s and its ankle sensors carry its weight", "[humanoid]") {
  HumanoidModel model(toy(), toy_servos());
  const double z0 = model.torso_pose().translation().z();
  const double lowest = hold(model, 10.0);
  CHECK(lowest > z0 - 0.01);
  CHECK_FALSE(model.torso_contact());
  CHECK(model.foot_contact(0));
  CHECK(model.foot_contact(1));
  const sim::ImuReading imu = model.imu();
  CHECK(std::abs(imu.roll) < 0.01);
  CHECK(std::abs(imu.pitch) < 0.01);
  CHECK(imu.acceleration.z() == Approx(9.81).margin(0.05));
  const double weight = model.mass() * 9.81;
  CHECK(model.ground_force_z() == Approx(weight).epsilon(0.001));
  // Each ankle carries the body above it, about half of everything but the feet.
  const double above = weight - 2 * model.description().link(0, sim::kAnkleRoll).mass * 9.81;
  CHECK(model.ankle_wrench(0).force.z() + model.ankle_wrench(1).force.z() == Approx(above).epsilon(0.002));
  CHECK(model.ankle_wrench(0).force.z() == Approx(above / 2).epsilon(0.05));
  // The ZMP from the two sensors is the contacts' own centre of pressure (the feet are at rest,
  // so their masses move nothing), and lies under the centre of mass.
  REQUIRE(model.zmp().has_value());
  REQUIRE(model.contact_cop().has_value());
  CHECK((*model.zmp() - *model.contact_cop()).norm() < 0.003);
  CHECK((*model.zmp() - model.center_of_mass().head<2>()).norm() < 0.005);
}

TEST_CASE("a hard push tips the humanoid over and a light one does not", "[humanoid]") {
  HumanoidModel light(toy(), toy_servos()), hard(toy(), toy_servos());
  hold(light, 0.5);
  hold(hard, 0.5);
  for (int t = 0; t < 100; ++t) {  // 0.1 s
    light.push_torso({20, 0, 0});
    hard.push_torso({400, 0, 0});
    light.step();
    hard.step();
  }
  bool light_fell = false, hard_fell = false;
  for (int t = 0; t < 3000; ++t) {
    light.step();
    hard.step();
    light_fell = light_fell || light.torso_contact();
    hard_fell = hard_fell || hard.torso_contact();
  }
  CHECK_FALSE(light_fell);
  CHECK(std::abs(light.imu().pitch) < 0.02);
  CHECK(hard_fell);
  CHECK(std::abs(hard.imu().pitch) > 1.0);
}

TEST_CASE("servo targets are clamped to the joint limits and non-finite ones refused", "[humanoid]") {
  HumanoidModel model(toy());
  JointVector q{};
  q[index(0, sim::kKnee)] = 5.0;  // limit 2.3
  model.set_targets(q);
  q[index(0, sim::kKnee)] = std::nan("");
  REQUIRE_THROWS_WITH(model.set_targets(q), Catch::Contains("target 3 is not finite"));
  sim::HumanoidConfig bad;
  bad.dt = 0.05;
  REQUIRE_THROWS_WITH(HumanoidModel(toy(), bad), Catch::Contains("dt 0.050000 must be in (0, 0.01]"));
}

TEST_CASE("a humanoid replays bit for bit, on its own thread too", "[humanoid]") {
  auto run = [] {
    HumanoidModel model(toy(), toy_servos());
    JointVector q{};
    for (int t = 0; t < 1500; ++t) {
      // Sway the hips: both feet load and unload.
      const double s = 0.1 * std::sin(2 * M_PI * t / 1000.0);
      q[index(0, sim::kHipRoll)] = q[index(1, sim::kHipRoll)] = s;
      q[index(0, sim::kAnkleRoll)] = q[index(1, sim::kAnkleRoll)] = -s;
      model.set_targets(q);
      model.step();
    }
    return model.joint_angles();
  };
  const JointVector a = run();
  JointVector b{}, c{};
  std::thread t1([&] { b = run(); });
  std::thread t2([&] { c = run(); });
  t1.join();
  t2.join();
  CHECK(a == b);
  CHECK(a == c);
}

TEST_CASE("HUBO's description loads: 55 kg, hips 0.70 m and the top of the torso 1.25 m above the soles", "[humanoid]") {
  const HumanoidDescription d = HumanoidDescription::from_urdf_file(std::string(GAITLAB_HUMANOID_MODELS_DIR) + "/hubo.urdf");
  CHECK(d.total_mass() == Approx(55.0).epsilon(0.01));
  HumanoidModel model(d);
  const double sole = model.sole_pose(0).translation().z();
  CHECK(model.link_pose(0, sim::kHipPitch).translation().z() - sole == Approx(0.70).margin(0.005));
  const sim::CollisionBox& torso = d.torso.boxes.front();
  const double top = (model.torso_pose() * torso.pose).translation().z() + 0.5 * torso.size.z();
  CHECK(top - sole == Approx(1.25).margin(0.01));
}

TEST_CASE("HUBO sways from foot to foot for 10 s; its ankle sensors' ZMP follows the centre of pressure and seed 000's Eq. 3",
          "[humanoid]") {
  HumanoidModel model(HumanoidDescription::from_urdf_file(std::string(GAITLAB_HUMANOID_MODELS_DIR) + "/hubo.urdf"));
  JointVector q{};
  double worst_zmp_error = 0.0, worst_settled_zmp_error = 0.0, zmp_left = 0.0, zmp_right = 0.0, worst_roll = 0.0;
  // Eq. 3, the seed's cart-table ZMP: y - (z / g) yddot of the centre of mass, yddot over +-10 ms;
  // compared once the sway is steady (after 3 s), at the middle of each 21-tick window.
  constexpr int kHalf = 10;
  std::deque<std::array<double, 4>> window;  // CoM y, z, ydot; the sensors' ZMP y
  double worst_eq3_error = 0.0, eq3_peak = 0.0, sensor_peak = 0.0;
  for (int t = 0; t < 10000; ++t) {
    const double s = 0.06 * std::sin(M_PI * model.time());  // a 2 s sway cycle, as two 1 s steps
    for (int side = 0; side < sim::kLegs; ++side) {
      q[index(side, sim::kHipRoll)] = s;
      q[index(side, sim::kAnkleRoll)] = -s;
    }
    model.set_targets(q);
    model.step();
    REQUIRE_FALSE(model.torso_contact());
    if (t < 100) continue;  // the first 0.1 s it drops its 1 mm and settles
    REQUIRE(model.zmp().has_value());
    const double error = (*model.zmp() - *model.contact_cop()).norm();
    worst_zmp_error = std::max(worst_zmp_error, error);
    if (t >= 1000) worst_settled_zmp_error = std::max(worst_settled_zmp_error, error);
    zmp_left = std::max(zmp_left, model.zmp()->y());
    zmp_right = std::min(zmp_right, model.zmp()->y());
    worst_roll = std::max(worst_roll, std::abs(model.imu().roll));
    const Eigen::Vector3d com = model.center_of_mass();
    window.push_back({com.y(), com.z(), model.center_of_mass_velocity().y(), model.zmp()->y()});
    if (window.size() > 2 * kHalf + 1) window.pop_front();
    if (t >= 3000 && window.size() == 2 * kHalf + 1) {
      const auto& mid = window[kHalf];
      const double yddot = (window.back()[2] - window.front()[2]) / (2 * kHalf * model.config().dt);
      const double eq3 = mid[0] - mid[1] / 9.81 * yddot;
      worst_eq3_error = std::max(worst_eq3_error, std::abs(eq3 - mid[3]));
      eq3_peak = std::max(eq3_peak, std::abs(eq3));
      sensor_peak = std::max(sensor_peak, std::abs(mid[3]));
    }
  }
  INFO("ZMP y from " << zmp_right << " to " << zmp_left << ", worst |ZMP - CoP| " << worst_zmp_error << ", after 1 s "
                      << worst_settled_zmp_error << "; Eq. 3: worst " << worst_eq3_error << " m, peaks " << eq3_peak
                      << " (Eq. 3) and " << sensor_peak << " (sensors)");
  // Measured: within 3.5 mm of the sensors, its peak 6 % short of theirs (58 against 62 mm): the
  // cart-table model leaves out the links' own rotation.
  CHECK(worst_eq3_error < 0.006);
  CHECK(eq3_peak == Approx(sensor_peak).epsilon(0.1));
  // The feet stay flat and still, so the sensors and the feet's weight account for every force
  // the ground applies: measured 0.1 mm once the start's jerk (3 mm at 0.18 s) has passed.
  CHECK(worst_zmp_error < 0.005);
  CHECK(worst_settled_zmp_error < 0.0005);
  // The load swings well towards each foot (the feet are 0.177 m apart) and the torso stays level.
  CHECK(zmp_left > 0.04);
  CHECK(zmp_right < -0.04);
  CHECK(worst_roll < 0.01);
}

TEST_CASE("the closed-form leg IK on HUBO's geometry puts the model's ankles where it was asked to", "[humanoid]") {
  const HumanoidDescription d = HumanoidDescription::from_urdf_file(std::string(GAITLAB_HUMANOID_MODELS_DIR) + "/hubo.urdf");
  const sim::gait::LegGeometry g = d.leg_geometry();
  CHECK(g.hip_offset_y == Approx(0.0885));
  CHECK(g.thigh == Approx(0.300));
  CHECK(g.shank == Approx(0.300));
  CHECK(g.ankle_height == Approx(0.100));
  HumanoidModel model(d);
  // A crouch with the left foot forward and out, the right back and turned: feet level, so the
  // IK is asked for a sole parallel to the torso.
  const Eigen::Vector3d left(0.08, g.hip_offset_y + 0.03, g.hip_offset_z - 0.62);
  const Eigen::Vector3d right(-0.05, -g.hip_offset_y, g.hip_offset_z - 0.66);
  const sim::gait::LegKinematics lk(g, sim::gait::Side::kLeft), rk(g, sim::gait::Side::kRight);
  const sim::gait::LegIkResult l = lk.inverse(left, 0.0), r = rk.inverse(right, 0.2);
  REQUIRE(l.reach == sim::gait::Reach::kReached);
  REQUIRE(r.reach == sim::gait::Reach::kReached);
  JointVector q{};
  const sim::gait::LegAngles* legs[2] = {&l.angles, &r.angles};
  for (int side = 0; side < sim::kLegs; ++side) {
    const double a[6] = {legs[side]->hip_yaw, legs[side]->hip_roll, legs[side]->hip_pitch,
                         legs[side]->knee, legs[side]->ankle_pitch, legs[side]->ankle_roll};
    for (int j = 0; j < sim::kLegJoints; ++j) q[index(side, j)] = a[j];
  }
  model.reset(q);
  const Eigen::Isometry3d torso = model.torso_pose();
  const Eigen::Vector3d targets[2] = {left, right};
  for (int side = 0; side < sim::kLegs; ++side) {
    INFO("side " << side);
    const Eigen::Isometry3d ankle = torso.inverse() * model.link_pose(side, sim::kAnkleRoll);
    CHECK((ankle.translation() - (targets[side] + Eigen::Vector3d(0, 0, g.ankle_height))).norm() < 1e-9);
    const double yaw = side == 0 ? 0.0 : 0.2;
    CHECK(ankle.linear().isApprox(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix(), 1e-9));
  }
}
