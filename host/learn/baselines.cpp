#include "host/learn/baselines.hpp"

#include <algorithm>
#include <array>

#include "host/config/config_error.hpp"
#include "host/learn/rng.hpp"

namespace gaitlab::host {

namespace {

constexpr int kJoints = 6;
constexpr int kLeftHip = 0;
constexpr int kRightHip = 3;
// Action j turns joint j by +10 steps, action j + 6 by -10 (MegaBalanceTask::action_to_joint).
constexpr int plus(int joint) { return joint; }
constexpr int minus(int joint) { return joint + kJoints; }

// The accelerometer's forward axis (sensor +Z, sim/mega/README.md) reads -sin(pitch): positive
// when the body leans back. Beyond this (about 3 degrees) `lean` turns the hips.
constexpr float kLeanDeadbandG = 0.05f;

Actor cycle(std::vector<int> actions) {
  return [actions = std::move(actions), i = size_t{0}](Env& env, const std::vector<float>&) mutable {
    return env.step(actions[i++ % actions.size()]);
  };
}

// Both joints of a pair +10, then both -10: moving every step, never undoing a move, never drifting.
std::vector<int> pair_cycle(int left, int right) { return {plus(left), plus(right), minus(left), minus(right)}; }
const std::vector<int> kGait = pair_cycle(kLeftHip, kRightHip);

}  // namespace

const std::vector<std::string>& mega_baseline_names() {
  static const std::vector<std::string> names = {"random",      "alternate-0", "alternate-1", "alternate-2",
                                                 "alternate-3", "alternate-4", "alternate-5", "gait-hips",
                                                 "gait-knees",  "gait-ankles", "lean"};
  return names;
}

ActorFactory mega_baseline(const std::string& name, const EnvSpec& spec, uint64_t seed) {
  const auto& names = mega_baseline_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    throw ConfigError("--baseline " + name + " is not a known baseline (known: " + joined(names) + ")");
  }
  if (spec.action_count != 2 * kJoints || spec.obs_dim < 6) {
    throw ConfigError("--baseline " + name + " drives the Mega's 12 actions; task " + spec.name + " has " +
                      std::to_string(spec.action_count) + " actions");
  }
  if (name == "random") {
    return [seed, episode = uint64_t{0}]() mutable -> Actor {
      return [rng = make_rng(seed, episode++)](Env& env, const std::vector<float>&) mutable {
        return env.step(static_cast<int>(uniform_index(rng, 2 * kJoints)));
      };
    };
  }
  if (name.rfind("alternate-", 0) == 0) {
    const int joint = name.back() - '0';
    return [joint] { return cycle({plus(joint), minus(joint)}); };
  }
  if (name.rfind("gait-", 0) == 0) {
    const int pair = name == "gait-hips" ? 0 : name == "gait-knees" ? 1 : 2;  // joints pair, pair + 3
    return [pair] { return cycle(pair_cycle(pair, pair + 3)); };
  }
  // lean: the hips turn toward level, one 10-step move at a time, the hip that lags the other in that
  // direction: the legs stay together instead of splaying, even at the price of an undo.
  // While level, the gait keeps the robot moving.
  return [] {
    return Actor([hips = std::array<int, 2>{0, 0}, last = -1, gait_step = size_t{0}](
                     Env& env, const std::vector<float>& obs) mutable {
      const int hip_joint[2] = {kLeftHip, kRightHip};
      const float leans_back = obs[2];
      if (leans_back <= kLeanDeadbandG && leans_back >= -kLeanDeadbandG) {
        last = kGait[gait_step++ % kGait.size()];
      } else {
        // Positive hip steps pitch the body forward (sim/mega/README.md).
        const int dir = leans_back > 0 ? 1 : -1;
        const int side = dir * hips[0] <= dir * hips[1] ? 0 : 1;
        last = dir > 0 ? plus(hip_joint[side]) : minus(hip_joint[side]);
      }
      for (int side = 0; side < 2; ++side) {
        if (last % kJoints == hip_joint[side]) hips[side] += last < kJoints ? 1 : -1;
      }
      return env.step(last);
    });
  };
}

}  // namespace gaitlab::host
