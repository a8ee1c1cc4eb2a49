#include "host/env/walker_task.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "common/splitmix64.hpp"

namespace gaitlab::host {

namespace {

template <class Model>
constexpr const char* task_name() {
  return std::is_same_v<Model, sim::Box2dWalkerModel> ? "walker" : "walker-ode";
}

// Models are neither copyable nor movable; returning a prvalue constructs the member in place.
template <class Model>
Model make_model(const WalkerTaskConfig& config) {
  if constexpr (std::is_same_v<Model, sim::WalkerModel>) {
    return Model(config.ode);
  } else {
    return Model();
  }
}

}  // namespace

template <class Model>
PlanarWalkerTask<Model>::PlanarWalkerTask(uint64_t seed, const WalkerTaskConfig& config)
    : config_(config),
      spec_{task_name<Model>(), Model::kObsDim, 0, Model::kActionDim, 300.0},
      model_(make_model<Model>(config)),
      seed_(seed) {
  if (config_.episode_steps < 1) {
    throw std::invalid_argument(std::string(task_name<Model>()) + ": episode_steps " +
                                std::to_string(config_.episode_steps) + " is not >= 1");
  }
}

template <class Model>
std::vector<float> PlanarWalkerTask<Model>::reset() {
  // Episode k of a task seeded s gets its own terrain seed; splitmix64 decorrelates neighbours.
  const auto obs = model_.reset(splitmix64(seed_ ^ splitmix64(episode_++)));
  steps_ = 0;
  running_ = true;
  return {obs.begin(), obs.end()};
}

template <class Model>
StepResult PlanarWalkerTask<Model>::step(const std::vector<float>& action) {
  const std::string& name = spec_.name;
  if (action.size() != static_cast<size_t>(spec_.action_dim)) {
    throw std::invalid_argument(name + ": action has " + std::to_string(action.size()) + " components, not " +
                                std::to_string(spec_.action_dim));
  }
  if (!running_) throw std::logic_error(name + ": step() before reset() or after the episode ended");
  std::array<float, 4> a{};
  for (size_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(action[i])) {
      throw std::invalid_argument(name + ": action component " + std::to_string(i) + " is not finite");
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

template class PlanarWalkerTask<sim::Box2dWalkerModel>;
template class PlanarWalkerTask<sim::WalkerModel>;

EnvFactory walker_factory(const WalkerTaskConfig& config) {
  return [config](uint64_t seed) -> std::unique_ptr<Env> { return std::make_unique<WalkerTask>(seed, config); };
}

EnvFactory ode_walker_factory(const WalkerTaskConfig& config) {
  return [config](uint64_t seed) -> std::unique_ptr<Env> { return std::make_unique<OdeWalkerTask>(seed, config); };
}

}  // namespace gaitlab::host
