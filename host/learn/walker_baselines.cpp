#include "host/learn/walker_baselines.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <optional>

#include "host/config/config_error.hpp"
#include "host/learn/gymnasium_heuristic.hpp"
#include "host/learn/hold_pose.hpp"
#include "host/learn/rng.hpp"

namespace gaitlab::host {
namespace {

constexpr int kObs = 24, kActions = 4;

// evaluate_episodes makes its actors on several workers at once, so a per-episode stream cannot
// come from a counter in the factory; it comes from the episode's first observation (its terrain
// and push), which makes it the same whichever worker plays it.
uint64_t observation_hash(const std::vector<float>& obs) {
  uint64_t h = 14695981039346656037ull;  // FNV-1a
  for (float v : obs) {
    uint32_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    h = (h ^ bits) * 1099511628211ull;
  }
  return h;
}

std::array<float, kObs> as_array(const std::vector<float>& obs) {
  std::array<float, kObs> a{};
  std::copy_n(obs.begin(), kObs, a.begin());
  return a;
}

}  // namespace

const std::vector<std::string>& walker_baseline_names() {
  static const std::vector<std::string> names = {"zero", "random", "hold-pose", "heuristic"};
  return names;
}

ActorFactory walker_baseline(const std::string& name, const EnvSpec& spec, uint64_t seed) {
  const auto& names = walker_baseline_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    throw ConfigError("--baseline " + name + " is not a known walker baseline (known: " + joined(names) + ")");
  }
  if (spec.obs_dim != kObs || spec.action_dim != kActions) {
    throw ConfigError("--baseline " + name + " drives a walker's 4 torques from its 24 observations; task " + spec.name +
                      " has " + std::to_string(spec.obs_dim) + " observations and " + std::to_string(spec.action_dim) +
                      " continuous actions");
  }
  if (name == "zero") {
    return [] { return Actor([](Env& env, const std::vector<float>&) { return env.step(std::vector<float>(kActions, 0.0f)); }); };
  }
  if (name == "random") {
    return [seed]() -> Actor {
      return [seed, rng = std::optional<Rng>()](Env& env, const std::vector<float>& obs) mutable {
        if (!rng) rng = make_rng(seed, observation_hash(obs));
        std::vector<float> a(kActions);
        for (float& v : a) v = static_cast<float>(uniform_symmetric(*rng));
        return env.step(a);
      };
    };
  }
  if (name == "hold-pose") {
    return [] { return Actor([](Env& env, const std::vector<float>& obs) { return env.step(hold_pose(obs)); }); };
  }
  return [] {
    return Actor([heuristic = GymnasiumHeuristic()](Env& env, const std::vector<float>& obs) mutable {
      const std::array<double, kActions> a = heuristic.act(as_array(obs));
      return env.step(std::vector<float>(a.begin(), a.end()));
    });
  };
}

}  // namespace gaitlab::host
