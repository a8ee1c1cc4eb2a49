#include "host/env/mega_balance.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "host/learn/config_error.hpp"

namespace gaitlab::host {

namespace {

constexpr int kMegaJoints = 6;

template <typename T>
void read_key(const nlohmann::json& j, const char* key, T& out) {
  if (!j.contains(key)) return;
  const auto& v = j.at(key);
  const std::string name = std::string("task.") + key;
  if constexpr (std::is_same_v<T, bool>) {
    if (!v.is_boolean()) throw ConfigError(name + ": " + v.dump() + " is not true or false");
    out = v.get<bool>();
  } else if constexpr (std::is_integral_v<T>) {
    if (!v.is_number_integer()) throw ConfigError(name + ": " + v.dump() + " is not an integer");
    out = v.get<T>();
  } else {
    if (!v.is_number()) throw ConfigError(name + ": " + v.dump() + " is not a number");
    out = v.get<T>();
  }
}

void require(bool ok, const char* key, const nlohmann::json& value, const char* rule) {
  if (!ok) throw ConfigError(std::string("task.") + key + ": " + value.dump() + " " + rule);
}

}  // namespace

MegaBalanceConfig mega_balance_config_from_json(const nlohmann::json& j, MegaBalanceConfig c) {
  if (!j.is_object()) throw ConfigError("task: " + j.dump() + " is not an object");
  static const char* const kKeys[] = {"step_size",       "tilt_threshold_deg", "reward_fall",
                                      "reward_in_range", "reward_still",       "still_accel_g",
                                      "up_axis",         "episode_steps",      "terminate_on_fall",
                                      "reset_pose"};
  for (const auto& [key, value] : j.items()) {
    bool known = false;
    for (const char* k : kKeys) known = known || key == k;
    if (!known) throw ConfigError("task." + key + ": unknown key (value " + value.dump() + ")");
  }
  read_key(j, "step_size", c.step_size);
  read_key(j, "tilt_threshold_deg", c.tilt_threshold_deg);
  read_key(j, "reward_fall", c.reward_fall);
  read_key(j, "reward_in_range", c.reward_in_range);
  read_key(j, "reward_still", c.reward_still);
  read_key(j, "still_accel_g", c.still_accel_g);
  read_key(j, "up_axis", c.up_axis);
  read_key(j, "episode_steps", c.episode_steps);
  read_key(j, "terminate_on_fall", c.terminate_on_fall);
  read_key(j, "reset_pose", c.reset_pose);
  require(c.step_size >= 1 && c.step_size <= 2048, "step_size", c.step_size, "is not in 1..2048");
  require(c.tilt_threshold_deg > 0 && c.tilt_threshold_deg < 90, "tilt_threshold_deg",
          c.tilt_threshold_deg, "is not in (0, 90)");
  require(c.still_accel_g >= 0, "still_accel_g", c.still_accel_g, "is negative");
  require(c.up_axis >= 0 && c.up_axis <= 2, "up_axis", c.up_axis, "is not 0, 1 or 2");
  require(c.episode_steps >= 1, "episode_steps", c.episode_steps, "is not >= 1");
  return c;
}

nlohmann::json to_json(const MegaBalanceConfig& c) {
  return {{"step_size", c.step_size},
          {"tilt_threshold_deg", c.tilt_threshold_deg},
          {"reward_fall", c.reward_fall},
          {"reward_in_range", c.reward_in_range},
          {"reward_still", c.reward_still},
          {"still_accel_g", c.still_accel_g},
          {"up_axis", c.up_axis},
          {"episode_steps", c.episode_steps},
          {"terminate_on_fall", c.terminate_on_fall},
          {"reset_pose", c.reset_pose}};
}

double tilt_deg(const RobotSample& s, int up_axis) {
  const auto& a = s.accel_g;
  const double norm = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  if (norm < 1e-9) return 90.0;  // free fall or a dead sensor: treat as the worst tilt
  const double c = std::clamp(a[static_cast<size_t>(up_axis)] / norm, -1.0, 1.0);
  return std::acos(c) * 180.0 / std::numbers::pi;
}

MegaBalanceTask::MegaBalanceTask(Robot& robot, const MegaBalanceConfig& config)
    : robot_(robot), config_(config), spec_{"mega-balance", 6, 2 * kMegaJoints} {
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
  std::vector<float> obs(6);
  for (size_t i = 0; i < 3; ++i) {
    obs[i] = static_cast<float>(s.accel_g[i]);
    obs[i + 3] = static_cast<float>(-s.accel_g[i]);
  }
  return obs;
}

std::vector<float> MegaBalanceTask::reset() {
  proto::JointCommand cmd{};
  cmd.count = kMegaJoints;
  cmd.mode = config_.reset_pose ? proto::CommandMode::AbsoluteSteps : proto::CommandMode::RelativeSteps;
  last_ = robot_.command(cmd);
  steps_ = 0;
  return observe(last_);
}

StepResult MegaBalanceTask::step(int action) {
  if (action < 0 || action >= spec_.action_count) {
    throw std::out_of_range("mega-balance: action " + std::to_string(action) + " is not in 0..11");
  }
  const auto [joint, delta] = action_to_joint(action, config_.step_size);
  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::RelativeSteps;
  cmd.count = kMegaJoints;
  cmd.targets[joint] = static_cast<int16_t>(delta);
  const RobotSample now = robot_.command(cmd);

  double accel_change = 0.0;
  for (size_t i = 0; i < 3; ++i) accel_change = std::max(accel_change, std::abs(now.accel_g[i] - last_.accel_g[i]));
  const bool still = !now.moved() || accel_change < config_.still_accel_g;

  StepResult r;
  r.fell = tilt_deg(now, config_.up_axis) > config_.tilt_threshold_deg;
  if (r.fell) {
    r.reward = config_.reward_fall;
  } else if (still) {
    r.reward = config_.reward_still;
  } else {
    r.reward = config_.reward_in_range;
  }
  ++steps_;
  r.terminated = r.fell && config_.terminate_on_fall;
  r.truncated = !r.terminated && steps_ >= config_.episode_steps;
  r.obs = observe(now);
  last_ = now;
  return r;
}

}  // namespace gaitlab::host
