#pragma once
// A continuous-action Env seen through a fixed grid of actions, so a discrete learner (DQN) can
// drive it: every one of the action_dim components takes one of `levels` evenly spaced values in
// [-1, 1], and action index k spells those choices in base `levels` (component 0 is the least
// significant digit). The walker with 3 levels has 3^4 = 81 actions: each motor full back, off or
// full forward.
#include <memory>
#include <string>
#include <vector>

#include "host/env/env.hpp"

namespace gaitlab::host {

class DiscretisedEnv : public Env {
 public:
  // Throws std::invalid_argument when inner is discrete, levels < 2, or the grid exceeds 4096 actions.
  DiscretisedEnv(std::unique_ptr<Env> inner, int levels);
  const EnvSpec& spec() const override { return spec_; }
  std::vector<float> reset() override { return inner_->reset(); }
  using Env::step;
  // Throws std::out_of_range for an index outside 0..action_count-1.
  StepResult step(int action) override;

  // The continuous action that index k stands for.
  std::vector<float> action_of(int index) const;
  int levels() const { return levels_; }

 private:
  std::unique_ptr<Env> inner_;
  int levels_;
  EnvSpec spec_;
};

// The factory's envs, each discretised with `levels` levels per component.
EnvFactory discretised_factory(EnvFactory inner, int levels);

}  // namespace gaitlab::host
