#include "host/env/mega_balance.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "host/config/config_fields.hpp"

namespace gaitlab::host {

namespace {

constexpr int kMegaJoints = 6;

const ConfigFields<MegaBalanceConfig>& task_fields() {
  using C = MegaBalanceConfig;
  using namespace config_range;
  static const ConfigFields<C> fields =
      ConfigFields<C>("task")
          .integer("step_size", &C::step_size, 1, 2048)
          .integer("action_ms", &C::action_ms, 0, 10000)
          .number("tilt_threshold_deg", &C::tilt_threshold_deg, [](double x) { return x > 0 && x < 90; },
                  "is not in (0, 90)")
          .number("reward_fall", &C::reward_fall, any, "")
          .number("reward_in_range", &C::reward_in_range, any, "")
          .number("reward_still", &C::reward_still, any, "")
          .number("reward_undo", &C::reward_undo, any, "")
          .number("still_accel_g", &C::still_accel_g, non_negative, "is negative")
          .integer("up_axis", &C::up_axis, 0, 2)
          .integer("episode_steps", &C::episode_steps, 1)
          .boolean("terminate_on_fall", &C::terminate_on_fall)
          .integer("get_up_after_falls", &C::get_up_after_falls, 0)
          .boolean("observe_joints", &C::observe_joints)
          .boolean("observe_action", &C::observe_action)
          .boolean("reset_pose", &C::reset_pose);
  return fields;
}

}  // namespace

MegaBalanceConfig mega_balance_preset(const std::string& preset) {
  MegaBalanceConfig c;
  if (preset == "pushes") {
    c.observe_joints = true;
    c.observe_action = true;
    c.get_up_after_falls = 20;
  }
  return c;
}

MegaBalanceConfig mega_balance_config_from_json(const nlohmann::json& j, MegaBalanceConfig base) {
  return task_fields().apply(j, base);
}

nlohmann::json to_json(const MegaBalanceConfig& c) { return task_fields().to_json(c); }

MegaBalanceTask::MegaBalanceTask(Robot& robot, const MegaBalanceConfig& config)
    : robot_(robot),
      config_(config),
      spec_{"mega-balance", 6 + (config.observe_joints ? kMegaJoints : 0) + (config.observe_action ? 2 * kMegaJoints : 0),
            2 * kMegaJoints} {
  const auto& caps = robot_.capabilities();
  if (caps.robot != proto::RobotKind::Mega || caps.joint_count != kMegaJoints) {
    throw std::invalid_argument(std::string("task mega-balance needs the Mega biped (6 stepper joints); ") +
                                robot_.describe() + " is a " + proto::robot_kind_name(caps.robot) +
                                " with " + std::to_string(caps.joint_count) + " joints");
  }
}

std::pair<int, int> MegaBalanceTask::action_to_joint(int action, int step_size) {
  return {action % kMegaJoints, action < kMegaJoints ? step_size : -step_size};
}

std::vector<float> MegaBalanceTask::observe(const RobotSample& s) const {
  std::vector<float> obs(static_cast<size_t>(spec_.obs_dim));
  for (size_t i = 0; i < 3; ++i) {
    obs[i] = static_cast<float>(s.accel_g[i]);
    obs[i + 3] = static_cast<float>(-s.accel_g[i]);
  }
  if (config_.observe_joints) {
    const auto& joints = robot_.capabilities().joints;
    for (size_t j = 0; j < kMegaJoints && j < s.positions.size(); ++j) {
      const double mid = 0.5 * (joints[j].min + joints[j].max);
      const double half = 0.5 * (joints[j].max - joints[j].min);
      obs[6 + j] = half > 0 ? static_cast<float>((s.positions[j] - mid) / half) : 0.0f;
    }
  }
  if (config_.observe_action && last_action_ >= 0) {
    obs[(config_.observe_joints ? 6 + kMegaJoints : 6) + static_cast<size_t>(last_action_)] = 1.0f;
  }
  return obs;
}

std::vector<float> MegaBalanceTask::reset() {
  proto::JointCommand cmd{};
  cmd.count = kMegaJoints;
  cmd.mode = config_.reset_pose ? proto::CommandMode::AbsoluteSteps : proto::CommandMode::RelativeSteps;
  last_ = command_that_runs(robot_, cmd);
  last_action_ = -1;
  steps_ = 0;
  falls_in_a_row_ = 0;
  return observe(last_);
}

StepResult MegaBalanceTask::step(int action) {
  if (action < 0 || action >= spec_.action_count) {
    throw std::out_of_range("mega-balance: action " + std::to_string(action) + " is not in 0..11");
  }
  const auto [joint, delta] = action_to_joint(action, config_.step_size);
  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::RelativeSteps;
  cmd.duration_ms = static_cast<uint16_t>(config_.action_ms);
  cmd.count = kMegaJoints;
  cmd.targets[joint] = static_cast<int16_t>(delta);
  RobotSample now = command_that_runs(robot_, cmd);

  double accel_change = 0.0;
  for (size_t i = 0; i < 3; ++i) accel_change = std::max(accel_change, std::abs(now.accel_g[i] - last_.accel_g[i]));
  const bool still = !now.moved() || accel_change < config_.still_accel_g;
  const bool undo = last_action_ >= 0 && action % kMegaJoints == last_action_ % kMegaJoints && action != last_action_;
  last_action_ = action;

  StepResult r;
  const double tilt = tilt_deg(now, config_.up_axis);
  r.fell = tilt > config_.tilt_threshold_deg;
  if (r.fell) {
    r.reward = config_.reward_fall;
  } else if (still) {
    r.reward = config_.reward_still;
  } else if (undo) {
    r.reward = config_.reward_undo;
  } else {
    r.reward = config_.reward_in_range;
  }
  falls_in_a_row_ = r.fell ? falls_in_a_row_ + 1 : 0;
  if (config_.get_up_after_falls > 0 && falls_in_a_row_ >= config_.get_up_after_falls) {
    proto::JointCommand home{};
    home.mode = proto::CommandMode::AbsoluteSteps;
    home.count = kMegaJoints;
    now = command_that_runs(robot_, home);
    falls_in_a_row_ = 0;
    last_action_ = -1;
  }
  ++steps_;
  r.terminated = r.fell && config_.terminate_on_fall;
  r.truncated = !r.terminated && steps_ >= config_.episode_steps;
  r.obs = observe(now);
  last_ = now;
  return r;
}

}  // namespace gaitlab::host
