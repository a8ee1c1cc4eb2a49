// Seed 000's walking pattern (sim/humanoid/gait/walking_pattern) and the controller that drives
// HUBO with it (sim/humanoid/walking_controller): the pattern's boundary conditions and
// continuity, and on the ODE model that the learner's two numbers decide whether HUBO walks. The
// numbers in these tests were found by scanning (sim/humanoid/README.md); the learner's job is to
// find them itself.
#include <catch2/catch.hpp>

#include <cmath>

#include "sim/humanoid/walking_controller.hpp"

namespace sim = gaitlab::sim;
namespace gait = gaitlab::sim::gait;

namespace {

gait::WalkParams walk_params(double step_length) {
  gait::WalkParams w;
  w.step_length_m = step_length;
  w.torso_height_m = 0.74;
  w.foot_spacing_m = 0.0885;
  return w;
}

sim::HumanoidDescription hubo() {
  return sim::HumanoidDescription::from_urdf_file(std::string(GAITLAB_HUMANOID_MODELS_DIR) + "/hubo.urdf");
}

struct WalkResult {
  int steps = 0;                  // completed without a fall
  double max_roll = 0.0, max_pitch = 0.0;  // rad, over the steps after the first
  double worst_placement = 0.0;   // |landed sole x - support sole x - step length|, m
  double torso_x = 0.0;
};

WalkResult walk(double step_length, double final_velocity, double sway, int steps) {
  sim::HumanoidModel model(hubo());
  gait::WalkParams w = walk_params(step_length);
  w.foot_spacing_m = model.description().leg_geometry().hip_offset_y;
  sim::WalkingController controller(model, w);
  controller.settle(1.0);
  WalkResult r;
  for (int k = 0; k < steps; ++k) {
    const sim::StepOutcome o = controller.step(final_velocity, sway);
    if (o.torso_contact) break;
    ++r.steps;
    if (k > 0) {
      r.max_roll = std::max(r.max_roll, o.max_abs_roll);
      r.max_pitch = std::max(r.max_pitch, o.max_abs_pitch);
    }
    // The foot that has just landed, measured from the support foot as it actually stands (the
    // pattern is open loop: the robot as a whole creeps and turns a little).
    const int support = controller.pattern().support() == gait::Side::kLeft ? 0 : 1;
    const double dx = model.sole_pose(1 - support).translation().x() - model.sole_pose(support).translation().x();
    r.worst_placement = std::max(r.worst_placement, std::abs(dx - step_length));
  }
  r.torso_x = model.torso_pose().translation().x();
  return r;
}

}  // namespace

TEST_CASE("the pattern lands the feet a step length apart and keeps the torso continuous", "[humanoid][walking]") {
  gait::WalkingPattern p(walk_params(0.15));
  const gait::PatternSample standing = p.at(0.3);
  CHECK(standing.torso.isApprox(Eigen::Vector3d(0, 0, 0.74)));
  Eigen::Vector3d last_torso = standing.torso;
  double last_vx = 0.0;
  for (int k = 0; k < 6; ++k) {
    p.begin_step(0.25, 0.06);
    const gait::PatternSample start = p.at(0.0), end = p.at(1.0);
    const double eps = 1e-6;
    const double vx0 = (p.at(eps).torso.x() - start.torso.x()) / eps;
    INFO("step " << k);
    CHECK((start.torso - last_torso).norm() < 1e-12);  // position carries over
    CHECK(vx0 == Approx(last_vx).margin(1e-4));         // and velocity
    // The torso ends halfway to the foot that has just landed, moving at the learned velocity.
    const size_t s = p.support() == gait::Side::kLeft ? 0 : 1;
    CHECK(end.torso.x() - p.support_x() == Approx(0.075));
    CHECK(p.end_velocity() == Approx(0.25));
    CHECK(end.sole[1 - s].x() == Approx(p.support_x() + 0.15));
    CHECK(end.on_ground[1 - s]);
    CHECK_FALSE(p.at(0.45).on_ground[1 - s]);
    // The sway leans towards the support foot and is back on the centre line when the feet swap.
    CHECK(p.at(0.5).torso.y() == Approx(p.support() == gait::Side::kLeft ? 0.06 : -0.06));
    CHECK(end.torso.y() == Approx(0.0).margin(1e-12));
    last_torso = end.torso;
    last_vx = p.end_velocity();
  }
  // Footprints 0 (left), 0.15 (right), 0.30 (left), ...: the last support foot is the sixth.
  CHECK(p.support_x() == Approx(0.75));
  REQUIRE_THROWS_WITH(p.begin_step(std::nan(""), 0.05), Catch::Contains("final_velocity must be finite"));
  gait::WalkParams bad = walk_params(0.0);
  bad.torso_height_m = 0.0;
  REQUIRE_THROWS_WITH(gait::WalkingPattern(bad), Catch::Contains("torso_height_m must be > 0, got 0"));
}

TEST_CASE("HUBO steps in place for 20 steps with the right sway and falls without one", "[humanoid][walking]") {
  const WalkResult good = walk(0.0, 0.0, 0.06, 20);
  INFO("sway 0.06: " << good.steps << " steps, max roll " << good.max_roll * 180 / M_PI << " deg");
  CHECK(good.steps == 20);
  CHECK(good.max_roll < 3.0 * M_PI / 180);
  CHECK(good.worst_placement < 0.01);
  // Without a sway the swing foot lifts while the weight is still over it.
  CHECK(walk(0.0, 0.0, 0.0, 20).steps < 5);
  // Too much, and the torso is thrown past the support foot.
  CHECK(walk(0.0, 0.0, 0.09, 20).steps < 20);
}

TEST_CASE("HUBO walks 20 steps of 15 cm when the cubic's final velocity is right", "[humanoid][walking]") {
  const WalkResult good = walk(0.15, 0.25, 0.065, 20);
  INFO("final velocity 0.25: " << good.steps << " steps, max pitch " << good.max_pitch * 180 / M_PI
                               << " deg, torso x " << good.torso_x << ", worst placement " << good.worst_placement);
  CHECK(good.steps == 20);
  CHECK(good.torso_x == Approx(20 * 0.15).margin(0.15));
  CHECK(good.worst_placement < 0.01);
  CHECK(good.max_pitch < 2.0 * M_PI / 180);  // the seed's failure bound
  // Too slow at the end of the step and the torso falls back; too fast and it pitches forward.
  CHECK(walk(0.15, 0.0, 0.065, 20).steps < 20);
  CHECK(walk(0.15, 0.5, 0.065, 20).steps < 20);
}

TEST_CASE("in single support the lifted foot's servos stay quiet and the sensors' ZMP is the contacts' own",
          "[humanoid][walking]") {
  // An explicit PD servo whose kd dt passes twice the inertia it moves chatters on a foot in the
  // air: the ankle servos then saturate at their 150 N m and the ankle sensors read hundreds of
  // newtons on a foot that carries nothing.
  sim::HumanoidModel model(hubo());
  gait::WalkParams w = walk_params(0.0);
  w.foot_spacing_m = model.description().leg_geometry().hip_offset_y;
  sim::WalkingController controller(model, w);
  controller.settle(1.0);
  double worst_ankle_torque = 0.0, worst_zmp_error = 0.0;
  int single_support_ticks = 0;
  for (int k = 0; k < 3; ++k) {
    controller.step(0.0, 0.06, [&](const sim::HumanoidModel& m, const gait::PatternSample& p) {
      const int swing = p.on_ground[0] ? 1 : 0;
      if (p.on_ground[0] == p.on_ground[1] || m.foot_contact(swing)) return;
      ++single_support_ticks;
      const sim::JointVector tau = m.joint_torques();
      for (int j : {sim::kAnklePitch, sim::kAnkleRoll}) {
        worst_ankle_torque = std::max(worst_ankle_torque, std::abs(tau[static_cast<size_t>(sim::kLegJoints * swing + j)]));
      }
      if (m.zmp() && m.contact_cop()) worst_zmp_error = std::max(worst_zmp_error, (*m.zmp() - *m.contact_cop()).norm());
    });
  }
  INFO("worst swing ankle torque " << worst_ankle_torque << " N m, worst |ZMP - CoP| " << worst_zmp_error << " m");
  CHECK(single_support_ticks > 1500);
  CHECK(worst_ankle_torque < 15.0);
  CHECK(worst_zmp_error < 0.005);
}
