#pragma once
// Deep Q-learning, seed 002 style (6-24-18-14-12 MLP, Adam, Smooth L1, actions drawn from
// softmax(Q*T)) with a "modern" SB3/CleanRL-style preset beside it. The whole algorithm, config to
// training loop, is dqn.cpp.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/env/env.hpp"
#include "host/learn/adam.hpp"
#include "host/config/config_error.hpp"
#include "host/learn/learner.hpp"
#include "host/learn/mlp.hpp"
#include "host/learn/replay_buffer.hpp"
#include "host/learn/rng.hpp"

namespace gaitlab::host {

struct DqnConfig {
  std::vector<int> hidden{24, 18, 14};  // hidden layer widths (seed 002: 24-18-14)
  double learning_rate = 1e-3;          // Adam step size (seed 002 leaves it open: ours)
  double adam_beta1 = 0.9;              // Adam first-moment decay
  double adam_beta2 = 0.999;            // Adam second-moment decay
  double adam_eps = 1e-8;               // Adam denominator guard
  double gamma = 0.9;                   // discount factor (seed 002 leaves it open: ours)
  std::string exploration = "softmax";  // "softmax": sample softmax(Q*T); "epsilon_greedy": eps schedule
  double temperature = 700;             // T in softmax(Q*T); seed 002 tried 100..30000, reports 700 and 7000
  double epsilon_start = 1.0;           // epsilon_greedy: epsilon at step 0
  double epsilon_end = 0.05;            // epsilon_greedy: epsilon after the decay
  int epsilon_decay_steps = 10000;      // epsilon_greedy: steps of the linear decay
  // epsilon_greedy: a random action is held for n steps, P(n) ~ 1/n^2 up to this (1 = one step).
  // Dabney et al.'s ez-greedy: where a lasting effect needs several like moves in a row (the Mega's
  // hips leaning against a push), one-step dithering rarely finds it.
  int epsilon_repeat_max = 1;
  int batch_size = 100;                 // transitions per gradient step (ours)
  int buffer_size = 100000;             // replay capacity in transitions (ours)
  int learning_starts = 100;            // steps stored before the first update (ours)
  int train_every = 1;                  // env steps per gradient step
  int target_update_every = 1;          // env steps between hard target syncs (1 = no separate target net)
  double tau = 1.0;                     // target sync mix: 1 = hard copy, <1 = Polyak average
  // Each stored transition sums this many rewards and bootstraps from the state that many steps on
  // (gamma^n). The Mega's fall comes several moves after the ones that could have prevented it; with
  // n = 1 that news travels back one update at a time.
  int n_step = 1;
  double huber_delta = 1.0;             // Smooth L1 switch point (1 = PyTorch smooth_l1_loss)
  double max_grad_norm = 0.0;           // clip the global gradient norm; 0 = no clipping
  int reward_window = 1000;             // reward-window score = mean of the last N rewards (seed 002: 1000)
  int checkpoint_every_episodes = 10;   // episodes between checkpoints (and one at the end)
};

// "seed002" (the paper's setup), "modern", "walker" (modern, sized for the discretised walker) or
// "pushes" (the pushed Mega); anything else throws ConfigError listing them.
DqnConfig dqn_preset(const std::string& name);
// Overrides fields of base from j (keys as in to_json). Unknown keys and bad values throw
// ConfigError naming "dqn.<key>" and the value.
DqnConfig dqn_config_from_json(const nlohmann::json& j, DqnConfig base);
nlohmann::json to_json(const DqnConfig& config);

class Dqn {
 public:
  Dqn(const DqnConfig& config, int obs_dim, int action_count, uint64_t seed);
  Dqn(const Dqn&) = delete;  // Adam holds pointers into this object's networks
  Dqn& operator=(const Dqn&) = delete;

  // Exploration: a sample from softmax(Q*T), or epsilon-greedy, per config.
  int act(const std::vector<float>& obs);
  int act_greedy(const std::vector<float>& obs) const;
  std::vector<float> q_values(const std::vector<float>& obs) const;

  // Stores the transition and trains per config; returns the TD loss of the update made, if any.
  // `terminated` (not truncated) stops bootstrapping from next_obs. With n_step > 1 a transition is
  // stored once its n rewards are in; at a termination the pending ones are stored with the rewards
  // to the end, and at a truncation they are dropped (the state n steps on never comes).
  std::optional<float> observe(const std::vector<float>& obs, int action, double reward,
                               const std::vector<float>& next_obs, bool terminated, bool truncated = false);

  // One gradient step on a sampled batch; returns its Smooth L1 TD loss. Precondition: buffer not empty.
  float update_once();
  // Copies (tau = 1) or blends the online network into the target network.
  void sync_target();

  // Networks, Adam, RNG, counters and the replay buffer; restore() expects the same config/dims.
  nlohmann::json checkpoint() const;
  void restore(const nlohmann::json& state);

  // {"learner":"dqn","obs_dim":..,"actions":..,"network":{...Mlp::to_json...}}
  nlohmann::json policy() const;
  // Greedy action of a saved policy (ties go to the lowest index, like act_greedy).
  static int policy_act(const nlohmann::json& policy, const std::vector<float>& obs);

  double epsilon() const;
  int64_t steps() const { return steps_; }
  int64_t updates() const { return updates_; }
  const DqnConfig& config() const { return config_; }
  ReplayBuffer& replay() { return replay_; }

 private:
  DqnConfig config_;
  int obs_dim_;
  int action_count_;
  Rng rng_;
  Mlp online_;
  Mlp target_;
  Eigen::VectorXf grad_;
  Adam adam_;
  ReplayBuffer replay_;
  ReplayBatch batch_;
  MlpWorkspace online_ws_;
  MlpWorkspace target_ws_;
  mutable MlpWorkspace act_ws_;
  mutable Eigen::MatrixXf act_input_;
  Eigen::MatrixXf grad_out_;
  Eigen::VectorXf td_diff_;
  Eigen::VectorXf td_grad_;
  std::vector<double> probs_;
  int64_t steps_ = 0;
  int64_t updates_ = 0;
  int held_action_ = 0;  // ez-greedy: the random action being held
  int hold_left_ = 0;    // ez-greedy: steps it is still held

  // n-step: the steps whose n rewards are not all in yet, oldest first.
  struct Pending {
    std::vector<float> obs;
    int action;
    double reward;
  };
  std::vector<Pending> pending_;

  int draw_hold_steps();
  void store_oldest_pending(const std::vector<float>& next_obs, bool terminated);
  const Eigen::MatrixXf& q_of(const std::vector<float>& obs) const;
};

// A saved policy parsed once, for `hostd eval` loops that act every step.
class DqnPolicy {
 public:
  explicit DqnPolicy(const nlohmann::json& policy);  // throws ConfigError on a malformed policy
  int act(const std::vector<float>& obs) const;        // greedy; ties go to the lowest index
  int obs_dim() const { return net_.input_size(); }
  int action_count() const { return net_.output_size(); }

 private:
  Mlp net_;
  mutable MlpWorkspace ws_;
};

// CleanRL-style loop: reset, act, step, observe, episode bookkeeping, ctx.on_episode per episode,
// checkpoint every config.checkpoint_every_episodes episodes and at the end, policy at the end.
// Stops when ctx.should_stop(total_steps, episodes) (checked every step; an episode cut short by the
// budget is not reported). Resumes from a checkpoint this function saved, if given.
void train_dqn(Env& env, const DqnConfig& config, uint64_t seed, TrainContext& ctx,
               const nlohmann::json* resume_from = nullptr);

}  // namespace gaitlab::host
