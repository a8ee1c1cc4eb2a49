#pragma once
// Deep Deterministic Policy Gradient (Lillicrap et al. 2016), CleanRL's ddpg_continuous_action
// layout: a tanh actor and a Q(s, a) critic on the shared Mlp / Adam, Polyak-averaged target
// networks, a replay buffer, Gaussian or Ornstein-Uhlenbeck exploration noise. All of it is ddpg.cpp.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "host/env/env.hpp"
#include "host/learn/adam.hpp"
#include "host/learn/learner.hpp"
#include "host/learn/mlp.hpp"
#include "host/learn/replay_buffer.hpp"
#include "host/learn/rng.hpp"

namespace gaitlab::host {

struct DdpgConfig {
  std::vector<int> actor_hidden{256, 256};   // actor hidden widths (ReLU)
  std::vector<int> critic_hidden{256, 256};  // critic hidden widths (ReLU); input is [obs; action]
  double actor_learning_rate = 3e-4;         // Adam step size of the actor
  double critic_learning_rate = 3e-4;        // Adam step size of the critic
  double gamma = 0.99;                       // discount factor
  double tau = 0.005;                        // target networks: target += tau * (online - target)
  int batch_size = 256;                      // transitions per gradient step
  int buffer_size = 1000000;                 // replay capacity in transitions
  int learning_starts = 25000;               // uniform random actions and no updates before this step
  int policy_frequency = 2;                  // critic steps per actor step (and target update)
  std::string noise = "gaussian";            // "gaussian" or "ou" (Ornstein-Uhlenbeck)
  double noise_std = 0.1;                    // Gaussian std, or the OU sigma
  double ou_theta = 0.15;                    // OU mean reversion rate
  double ou_dt = 0.01;                       // OU time step
  // Rewards stored for training are clipped to [-reward_clip, reward_clip]; 0 = no clip (see
  // clip_reward). Episode returns in the log stay unclipped.
  double reward_clip = 0.0;
  int checkpoint_every_episodes = 10;        // episodes between checkpoints (and one at the end)
};

// "cleanrl" (the struct defaults) or "walker" (128-128, rewards clipped to +-1); anything else throws
// ConfigError listing both.
DdpgConfig ddpg_preset(const std::string& name);
// Overrides fields of base from j; unknown keys and bad values throw ConfigError naming "ddpg.<key>".
DdpgConfig ddpg_config_from_json(const nlohmann::json& j, DdpgConfig base);
nlohmann::json to_json(const DdpgConfig& config);

struct DdpgLosses {
  float critic_loss = 0.0f;              // mean squared TD error
  std::optional<float> actor_loss;       // -mean Q(s, actor(s)), on policy steps only
};

class Ddpg {
 public:
  Ddpg(const DdpgConfig& config, int obs_dim, int action_dim, uint64_t seed);
  Ddpg(const Ddpg&) = delete;  // Adam holds pointers into this object's networks
  Ddpg& operator=(const Ddpg&) = delete;

  std::vector<float> act_greedy(const std::vector<float>& obs) const;  // tanh(actor(obs))
  // Uniform random before learning_starts, then greedy + noise clipped to [-1, 1].
  std::vector<float> act(const std::vector<float>& obs);
  void reset_noise();  // start of an episode: the OU process restarts from 0

  // Stores the transition, counts the step, and trains once learning has started.
  std::optional<DdpgLosses> observe(const std::vector<float>& obs, const std::vector<float>& action, double reward,
                                    const std::vector<float>& next_obs, bool terminated);
  DdpgLosses update_once();  // precondition: buffer not empty

  float q_value(const std::vector<float>& obs, const std::vector<float>& action) const;

  nlohmann::json checkpoint() const;
  void restore(const nlohmann::json& state);  // same config and dims as the run that saved it
  // {"learner":"ddpg","obs_dim":..,"action_dim":..,"output_activation":"tanh","network":{Mlp::to_json}}
  nlohmann::json policy() const;
  // Action of a saved policy (parses it each call: for one-off use; loops keep a DdpgPolicy).
  static std::vector<float> policy_act(const nlohmann::json& policy, const std::vector<float>& obs);

  int64_t steps() const { return steps_; }
  int64_t updates() const { return updates_; }
  const DdpgConfig& config() const { return config_; }
  const Mlp& actor() const { return actor_; }
  const Mlp& critic() const { return critic_; }

 private:
  DdpgConfig config_;
  int obs_dim_;
  int action_dim_;
  Rng rng_;
  Mlp actor_;
  Mlp critic_;
  Mlp actor_target_;
  Mlp critic_target_;
  Eigen::VectorXf actor_grad_;
  Eigen::VectorXf critic_grad_;
  Adam actor_adam_;
  Adam critic_adam_;
  VectorReplayBuffer replay_;
  VectorReplayBatch batch_;
  Eigen::VectorXf ou_state_;
  MlpWorkspace actor_ws_;
  MlpWorkspace critic_ws_;
  MlpWorkspace target_ws_;
  mutable MlpWorkspace act_ws_;
  int64_t steps_ = 0;
  int64_t updates_ = 0;
};

// A saved DDPG policy, for `hostd eval`.
class DdpgPolicy {
 public:
  explicit DdpgPolicy(const nlohmann::json& policy);  // throws ConfigError on a malformed policy
  std::vector<float> act(const std::vector<float>& obs) const;
  int obs_dim() const { return net_.input_size(); }
  int action_dim() const { return net_.output_size(); }

 private:
  Mlp net_;
  mutable MlpWorkspace ws_;
};

// CleanRL-style loop: ctx.on_episode per episode (extra: losses, updates), checkpoint every
// config.checkpoint_every_episodes and at the end, policy at the end; stops when
// ctx.should_stop(total_steps, episodes) (checked every step).
void train_ddpg(Env& env, const DdpgConfig& config, uint64_t seed, TrainContext& ctx,
                const nlohmann::json* resume = nullptr);

}  // namespace gaitlab::host
