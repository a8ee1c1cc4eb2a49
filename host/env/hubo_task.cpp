#include "host/env/hubo_task.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "sim/humanoid/walking_controller.hpp"

namespace gaitlab::host {
namespace {

// The centre of mass's acceleration is the change of its velocity over this many ticks: one
// tick's difference carries every contact impact.
constexpr int kAccelerationTicks = 20;

std::vector<double> grid(double step, int count) {
  std::vector<double> g;
  for (int k = 0; k <= count; ++k) g.push_back(step * k);
  return g;
}

void check(const HuboTaskConfig& c) {
  auto fail = [](const std::string& what) { throw std::invalid_argument("hubo: " + what); };
  if (c.steps_per_trial < 1) fail("steps_per_trial " + std::to_string(c.steps_per_trial) + " must be >= 1");
  if (!(c.roll_bound_deg > 0.0)) fail("roll_bound_deg " + std::to_string(c.roll_bound_deg) + " must be > 0");
  if (!(c.pitch_bound_deg > 0.0)) fail("pitch_bound_deg " + std::to_string(c.pitch_bound_deg) + " must be > 0");
  if (!(c.settle_s >= 0.0)) fail("settle_s " + std::to_string(c.settle_s) + " must be >= 0");
  if (c.trajectory_every_ticks < 1)
    fail("trajectory_every_ticks " + std::to_string(c.trajectory_every_ticks) + " must be >= 1");
}

}  // namespace

HuboWalk::HuboWalk(const HuboTaskConfig& config)
    : config_(config),
      sways_(config.sway_grid.empty() ? grid(0.005, 20) : config.sway_grid),
      velocities_(config.velocity_grid.empty() ? grid(0.05, 12) : config.velocity_grid) {
  check(config_);
  description_ = std::make_unique<sim::HumanoidDescription>(
      sim::HumanoidDescription::from_urdf_file(std::string(GAITLAB_HUMANOID_MODELS_DIR) + "/hubo.urdf"));
  model_ = std::make_unique<sim::HumanoidModel>(*description_);
}

HuboWalk::~HuboWalk() = default;

int HuboWalk::next_support() const {
  // The pattern alternates, and steps from the left first.
  return controller_->pattern().steps() == 0 || controller_->pattern().support() == sim::gait::Side::kRight ? 0 : 1;
}

HuboStates HuboWalk::observe() const {
  const int support = next_support();
  const double mirror = support == 0 ? 1.0 : -1.0;
  const Eigen::Vector3d sole = model_->sole_pose(support).translation();
  const double y = model_->torso_pose().translation().y() - sole.y();
  const double ydot = model_->torso_velocity().y();
  const double x = model_->center_of_mass().x() - sole.x();
  return {{mirror * y, mirror * ydot}, {x, com_velocity_x_, com_acceleration_x_}};
}

HuboStates HuboWalk::reset(const TickObserver& observe_tick) {
  model_->reset();
  sim::gait::WalkParams walk;
  walk.step_length_m = config_.step_length_m;
  walk.torso_height_m = config_.torso_height_m;
  walk.foot_spacing_m = description_->leg_geometry().hip_offset_y;
  controller_ = std::make_unique<sim::WalkingController>(*model_, walk);
  sim::WalkingController::TickObserver tick;
  if (observe_tick)
    tick = [&](const sim::HumanoidModel& m, const sim::gait::PatternSample& p) { observe_tick(m, p, 0); };
  controller_->settle(config_.settle_s, tick);
  steps_ = 0;
  running_ = true;
  com_velocity_x_ = model_->center_of_mass_velocity().x();
  com_acceleration_x_ = 0.0;
  return observe();
}

HuboStepReport HuboWalk::step(double final_velocity, double sway, const TickObserver& observe_tick) {
  if (!running_) throw std::logic_error("hubo: step() before reset() or after the trial ended");
  const int support = next_support();
  const int swing = 1 - support;
  bool swing_landed = false;
  double support_x_at_touchdown = 0.0;
  const double roll_bound = config_.roll_bound_deg / kRadToDeg, pitch_bound = config_.pitch_bound_deg / kRadToDeg;
  HuboStepReport r;
  const int step_index = steps_ + 1;
  std::array<double, kAccelerationTicks> past{};  // the CoM's x velocity, the last ticks, as a ring
  past.fill(com_velocity_x_);
  int tick_count = 0;
  const double dt = model_->config().dt;
  auto tick = [&](const sim::HumanoidModel& m, const sim::gait::PatternSample& p) {
    if (!swing_landed && p.on_ground[static_cast<size_t>(swing)] && tick_count > 0) {
      swing_landed = true;
      support_x_at_touchdown = m.sole_pose(support).translation().x();
      r.placement_error_m =
          std::abs(m.sole_pose(swing).translation().x() - support_x_at_touchdown - config_.step_length_m);
    }
    const sim::ImuReading imu = m.imu();
    if (r.failure == HuboFailure::kNone) {
      // Both bounds are checked at every tick (the seed: "at all times"); the first crossed is blamed.
      if (m.torso_contact() || std::abs(imu.pitch) > pitch_bound) {
        r.failure = HuboFailure::kFall;
      } else if (std::abs(imu.roll) > roll_bound) {
        r.failure = HuboFailure::kRoll;
      }
    }
    const double vx = m.center_of_mass_velocity().x();
    double& oldest = past[static_cast<size_t>(tick_count % kAccelerationTicks)];
    com_acceleration_x_ = (vx - oldest) / (kAccelerationTicks * dt);
    oldest = vx;
    com_velocity_x_ = vx;
    ++tick_count;
    if (observe_tick) observe_tick(m, p, step_index);
  };
  const sim::StepOutcome o = controller_->step(final_velocity, sway, tick);
  ++steps_;
  r.max_roll_deg = o.max_abs_roll * kRadToDeg;
  r.max_pitch_deg = o.max_abs_pitch * kRadToDeg;
  if (swing_landed) r.support_slip_m = std::abs(model_->sole_pose(support).translation().x() - support_x_at_touchdown);
  r.coronal_reward = r.failure == HuboFailure::kRoll ? config_.reward_failure : 0.0;
  r.sagittal_reward = r.failure == HuboFailure::kFall ? config_.reward_fall
                                                      : std::max(0.0, 1.0 - r.max_pitch_deg / config_.pitch_bound_deg);
  r.trial_over = r.failure != HuboFailure::kNone || steps_ >= config_.steps_per_trial;
  r.success = r.trial_over && r.failure == HuboFailure::kNone;
  r.next = observe();
  if (r.trial_over) running_ = false;
  return r;
}

}  // namespace gaitlab::host
