#pragma once
// Seed 000's learning on HUBO: a coronal CMAC-Q agent that picks the sway and, on hubo-forward, a
// sagittal one that picks the cubic's final velocity, deciding once per step on HuboWalk
// (host/env/hubo_task.hpp). The seed's two stages: the coronal agent learns first, stepping in
// place (hubo-step); then the sagittal agent is added on top of the trained coronal one, which
// keeps acting greedily and keeps learning from its own reward (hubo-forward, --init-from).
//
// A trial is one walking attempt of up to steps_per_trial steps from a fresh robot; it succeeds
// when it walks them all inside the posture bounds. Each agent explores a whole trial at a time:
// a 20-step trial with a random choice at every step almost never survives, and epsilon decays
// only on successes. Converged (ConvergenceTracker): every learning agent's epsilon has reached 0
// and the `confirm_trials` trials after that succeeded.
#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "host/env/hubo_task.hpp"
#include "host/learn/cmac_q.hpp"

namespace gaitlab::host {

struct HuboTrialReport {
  int trial = 0;  // from 1
  bool success = false;
  int steps = 0;
  double sway_m = 0.0, final_velocity_mps = 0.0;           // the first step's choices
  double max_roll_deg = 0.0, max_pitch_deg = 0.0;          // after the first step
  double worst_placement_m = 0.0, mean_placement_m = 0.0;  // after the first step (HuboStepReport)
  double worst_support_slip_m = 0.0;
  bool explored = false;
  double episode_return = 0.0;  // the trained agent's rewards
};

class HuboLearner {
 public:
  // hubo-step trains `agent` as the coronal agent; hubo-forward trains it as the sagittal one,
  // beside a coronal agent that starts fresh with seed 000's in-place settings unless
  // adopt_coronal() gives it a trained one.
  HuboLearner(const std::string& task, const HuboTaskConfig& walk, const CmacQConfig& agent, uint64_t seed,
              int confirm_trials = 3);

  // hubo-forward: the coronal agent of a trained hubo-step run (its checkpoint's "coronal" and
  // the cmac-q config it trained with). Throws ConfigError when its grid differs from this task's.
  void adopt_coronal(const nlohmann::json& coronal_checkpoint, const CmacQConfig& coronal_config);

  // One training trial: act, learn, decay epsilon.
  HuboTrialReport train_trial(const HuboWalk::TickObserver& observe = {});
  // One greedy trial without learning or exploring (an evaluation episode).
  HuboTrialReport evaluate(const HuboWalk::TickObserver& observe = {});

  bool converged() const { return convergence_.converged(); }
  int converged_at() const { return convergence_.converged_at(); }
  int trials() const { return trials_; }
  int64_t total_steps() const { return total_steps_; }
  double coronal_epsilon() const { return coronal_.epsilon(); }
  double sagittal_epsilon() const { return sagittal_ ? sagittal_->epsilon() : 0.0; }
  const HuboWalk& walk() const { return walk_; }
  bool forward() const { return sagittal_.has_value(); }

  // Everything a resume needs; policy() is the greedy part of it.
  nlohmann::json checkpoint() const;
  void restore(const nlohmann::json& state);
  nlohmann::json policy() const;
  // A policy() for evaluate(): the agents' tables and state maxima, without the training state.
  void load_policy(const nlohmann::json& policy);

 private:
  HuboTrialReport run_trial(bool learn, const HuboWalk::TickObserver& observe);

  std::string task_;
  HuboWalk walk_;
  CmacQConfig coronal_config_;
  CmacPlaneAgent coronal_;
  std::optional<CmacPlaneAgent> sagittal_;
  ConvergenceTracker convergence_;
  Rng rng_;
  int trials_ = 0;
  int64_t total_steps_ = 0;
};

}  // namespace gaitlab::host
