#include "host/env/walker_task.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "common/splitmix64.hpp"

namespace gaitlab::host {

namespace {

// Episode k of a task seeded s gets its own terrain seed; splitmix64 decorrelates neighbours.
using gaitlab::splitmix64;

}  // namespace

WalkerTask::WalkerTask(uint64_t seed, const WalkerTaskConfig& config)
    : config_(config),
      spec_{"walker", sim::WalkerModel::kObsDim, 0, sim::WalkerModel::kActionDim, 300.0},
      model_(config.sim),
      seed_(seed) {
  if (config_.episode_steps < 1) throw std::invalid_argument("walker: episode_steps must be >= 1");
}

std::vector<float> WalkerTask::reset() {
  const auto obs = model_.reset(splitmix64(seed_ ^ splitmix64(episode_++)));
  steps_ = 0;
  running_ = true;
  return {obs.begin(), obs.end()};
}

StepResult WalkerTask::step(const std::vector<float>& action) {
  if (action.size() != static_cast<size_t>(spec_.action_dim)) {
    throw std::invalid_argument("walker: action has " + std::to_string(action.size()) + " components, not " +
                                std::to_string(spec_.action_dim));
  }
  if (!running_) throw std::logic_error("walker: step() before reset() or after the episode ended");
  std::array<float, 4> a{};
  for (size_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(action[i])) {
      throw std::invalid_argument("walker: action component " + std::to_string(i) + " is not finite");
    }
    a[i] = action[i];
  }
  const auto r = model_.step(a);
  ++steps_;
  StepResult out;
  out.obs.assign(r.obs.begin(), r.obs.end());
  out.reward = r.reward;
  out.terminated = r.terminated;
  out.fell = r.hull_contact;
  out.truncated = !r.terminated && steps_ >= config_.episode_steps;
  if (out.terminated || out.truncated) running_ = false;
  return out;
}

EnvFactory walker_factory(const WalkerTaskConfig& config) {
  return [config](uint64_t seed) -> std::unique_ptr<Env> { return std::make_unique<WalkerTask>(seed, config); };
}

}  // namespace gaitlab::host
