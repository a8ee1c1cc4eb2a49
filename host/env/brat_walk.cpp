#include "host/env/brat_walk.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "common/splitmix64.hpp"
#include "host/config/config_fields.hpp"

namespace gaitlab::host {

namespace {

constexpr int kBratJoints = 6;
constexpr int kUpAxis = 2;  // the MPU6050 is mounted level with +Z up (docs/brat.md)
constexpr int16_t kNeutralUs = 1500;

// docs/brat.md: 1500 us = 0 rad, +-1000 us = +-90 degrees, the same for every HS-645.
double pulse_rad(int16_t pulse_us) { return (pulse_us - kNeutralUs) * (std::numbers::pi / 2.0) / 1000.0; }

const ConfigFields<BratWalkConfig>& task_fields() {
  using C = BratWalkConfig;
  using namespace config_range;
  static const ConfigFields<C> fields =
      ConfigFields<C>("task")
          .integer("move_ms", &C::move_ms, 20, 5000)
          .integer("episode_steps", &C::episode_steps, 1)
          .boolean("observe_joints", &C::observe_joints)
          .boolean("observe_action", &C::observe_action)
          .boolean("observe_phase", &C::observe_phase)
          .integer("gait_period_ms", &C::gait_period_ms, 100, 10000)
          .number("action_range", &C::action_range, [](double x) { return x > 0 && x <= 1; }, "is not in (0, 1]")
          .number("energy_cost", &C::energy_cost, non_negative, "is negative")
          .number("jerk_cost", &C::jerk_cost, non_negative, "is negative")
          .number("fall_penalty", &C::fall_penalty, non_negative, "is negative")
          .number("survival_reward", &C::survival_reward, any, "")
          .number("tilt_fall_deg", &C::tilt_fall_deg, [](double x) { return x > 0 && x < 90; }, "is not in (0, 90)")
          .integer("settle_ms", &C::settle_ms, 0, 10000);
  return fields;
}

}  // namespace

BratWalkConfig brat_walk_config_from_json(const nlohmann::json& j, BratWalkConfig base) {
  return task_fields().apply(j, base);
}

nlohmann::json to_json(const BratWalkConfig& c) { return task_fields().to_json(c); }

BratWalkTask::BratWalkTask(Robot& robot, const BratWalkConfig& config, WalkOracle* oracle, WalkOperator* op,
                           uint64_t seed)
    : robot_(robot), config_(config), oracle_(oracle), operator_(op), seed_(seed) {
  const auto& caps = robot_.capabilities();
  bool servos = caps.joint_count == kBratJoints;
  for (int j = 0; servos && j < kBratJoints; ++j) servos = caps.joints[j].kind == proto::JointKind::ServoMicros;
  if (caps.robot != proto::RobotKind::Brat || !servos) {
    throw std::invalid_argument(std::string("task brat-walk needs the BRAT (6 servo joints); ") + robot_.describe() +
                                " is a " + proto::robot_kind_name(caps.robot) + " with " +
                                std::to_string(caps.joint_count) + " joints");
  }
  joints_.assign(caps.joints, caps.joints + kBratJoints);
  const int obs = 3 + (config_.observe_joints ? kBratJoints : 0) + (config_.observe_action ? kBratJoints : 0) +
                  (config_.observe_phase ? 2 : 0);
  spec_ = EnvSpec{"brat-walk", obs, 0, kBratJoints, 0.0};
  prev_action_.assign(kBratJoints, 0.0f);
  prev_delta_rad_.assign(kBratJoints, 0.0);
  pulses_.assign(kBratJoints, kNeutralUs);
}

int16_t BratWalkTask::action_to_pulse(int joint, float a) const {
  const proto::JointSpec& s = joints_[static_cast<size_t>(joint)];
  const double u = std::clamp(static_cast<double>(a), -1.0, 1.0) * config_.action_range;
  return static_cast<int16_t>(std::lround(0.5 * (s.min + s.max) + u * 0.5 * (s.max - s.min)));
}

std::vector<float> BratWalkTask::observe(const RobotSample& s) const {
  std::vector<float> obs;
  obs.reserve(static_cast<size_t>(spec_.obs_dim));
  for (double a : s.accel_g) obs.push_back(static_cast<float>(a));
  if (config_.observe_joints) {
    for (int j = 0; j < kBratJoints; ++j) {
      const proto::JointSpec& js = joints_[static_cast<size_t>(j)];
      const double p = j < static_cast<int>(s.positions.size()) ? s.positions[static_cast<size_t>(j)] : kNeutralUs;
      obs.push_back(static_cast<float>(2.0 * (p - js.min) / std::max(1, js.max - js.min) - 1.0));
    }
  }
  if (config_.observe_action) obs.insert(obs.end(), prev_action_.begin(), prev_action_.end());
  if (config_.observe_phase) {
    const double phase = 2.0 * std::numbers::pi * steps_ * config_.move_ms / config_.gait_period_ms;
    obs.push_back(static_cast<float>(std::sin(phase)));
    obs.push_back(static_cast<float>(std::cos(phase)));
  }
  return obs;
}

std::vector<float> BratWalkTask::reset() {
  if (oracle_) {
    oracle_->reset_world(splitmix64(seed_ ^ splitmix64(static_cast<uint64_t>(episode_))));
  } else if (operator_) {
    operator_->stand_up(episode_);
  }
  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::AbsoluteMicros;
  cmd.count = kBratJoints;
  cmd.duration_ms = static_cast<uint16_t>(config_.settle_ms);
  for (int j = 0; j < kBratJoints; ++j) {
    const proto::JointSpec& s = joints_[static_cast<size_t>(j)];
    const int16_t p = std::clamp<int16_t>(kNeutralUs, s.min, s.max);
    cmd.targets[j] = p;
    pulses_[static_cast<size_t>(j)] = p;
    // The action that asks for p (the inverse of action_to_pulse).
    const double half = 0.5 * std::max(1, s.max - s.min) * config_.action_range;
    prev_action_[static_cast<size_t>(j)] = static_cast<float>((p - 0.5 * (s.min + s.max)) / half);
  }
  const RobotSample sample = command_that_runs(robot_, cmd);
  std::fill(prev_delta_rad_.begin(), prev_delta_rad_.end(), 0.0);
  last_distance_ = oracle_ ? oracle_->truth().distance : 0.0;
  start_distance_ = last_distance_;  // a truth file counts from the rig's start, not this episode's
  distance_ = 0.0;
  steps_ = 0;
  ++episode_;
  running_ = true;
  return observe(sample);
}

StepResult BratWalkTask::step(const std::vector<float>& action) {
  if (!running_) throw std::logic_error("brat-walk: step() before reset() or after the episode ended");
  if (action.size() != static_cast<size_t>(kBratJoints)) {
    throw std::invalid_argument("brat-walk: action has " + std::to_string(action.size()) + " components, not 6");
  }
  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::AbsoluteMicros;
  cmd.count = kBratJoints;
  cmd.duration_ms = static_cast<uint16_t>(config_.move_ms);
  double energy = 0.0;
  double jerk = 0.0;
  for (int j = 0; j < kBratJoints; ++j) {
    const size_t k = static_cast<size_t>(j);
    if (!std::isfinite(action[k])) {
      throw std::invalid_argument("brat-walk: action component " + std::to_string(j) + " is not finite");
    }
    const int16_t p = action_to_pulse(j, action[k]);
    cmd.targets[j] = p;
    const double delta = pulse_rad(p) - pulse_rad(pulses_[k]);
    energy += std::abs(delta);
    jerk += std::abs(delta - prev_delta_rad_[k]);
    prev_delta_rad_[k] = delta;
    pulses_[k] = p;
  }
  const RobotSample sample = command_that_runs(robot_, cmd);
  prev_action_ = action;

  StepResult r;
  if (oracle_) {
    const WalkTruth t = oracle_->truth();
    r.reward = t.distance - last_distance_;
    last_distance_ = t.distance;
    distance_ = t.distance - start_distance_;
    r.fell = t.fallen;
  } else {
    r.fell = tilt_deg(sample, kUpAxis) > config_.tilt_fall_deg;
    if (!r.fell) r.reward = config_.survival_reward;
  }
  r.reward -= config_.energy_cost * energy + config_.jerk_cost * jerk;
  ++steps_;
  if (r.fell) r.reward -= config_.fall_penalty;
  r.terminated = r.fell;
  r.truncated = !r.terminated && steps_ >= config_.episode_steps;
  if ((r.terminated || r.truncated) && !oracle_ && operator_) {
    if (const auto d = operator_->distance_walked(episode_)) {
      r.reward += *d;
      distance_ = *d;
    }
  }
  if (r.terminated || r.truncated) running_ = false;
  r.obs = observe(sample);
  return r;
}

}  // namespace gaitlab::host
