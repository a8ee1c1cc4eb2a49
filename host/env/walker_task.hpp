#pragma once
// Task `walker`: the planar walker (sim/walker, Gymnasium BipedalWalker-v3 normal) in-process:
// 24 observations, 4 continuous actions in [-1, 1], solved at 300, 1600 steps per episode. Every
// reset draws a new terrain and push from the task's seed, so the same seed replays the same
// sequence of episodes.
#include <cstdint>
#include <vector>

#include "host/env/env.hpp"
#include "sim/walker/walker_model.hpp"

namespace gaitlab::host {

struct WalkerTaskConfig {
  int episode_steps = 1600;  // truncation (Gymnasium's TimeLimit for BipedalWalker-v3)
  sim::WalkerConfig sim;
};

class WalkerTask : public Env {
 public:
  explicit WalkerTask(uint64_t seed, const WalkerTaskConfig& config = {});
  const EnvSpec& spec() const override { return spec_; }
  std::vector<float> reset() override;
  using Env::step;
  // Throws std::invalid_argument for a wrong length or a non-finite component, std::logic_error
  // when called before reset() or after the episode ended.
  StepResult step(const std::vector<float>& action) override;

  const sim::WalkerModel& model() const { return model_; }
  int episode_step() const { return steps_; }

 private:
  WalkerTaskConfig config_;
  EnvSpec spec_;
  sim::WalkerModel model_;
  uint64_t seed_;
  uint64_t episode_ = 0;
  int steps_ = 0;
  bool running_ = false;
};

// Each call builds an independent WalkerTask from its seed (safe to use on its own thread).
EnvFactory walker_factory(const WalkerTaskConfig& config = {});

}  // namespace gaitlab::host
