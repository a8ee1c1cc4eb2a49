#pragma once
// Augmented Random Search (Mania, Guy & Recht 2018): a linear policy improved by finite differences
// along random directions. V1 / V2 (running state normalisation) and their -t variants (only the b
// best directions step). The whole algorithm, config to training loop, is ars.cpp.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "host/env/env.hpp"
#include "host/learn/learner.hpp"
#include "host/learn/normalizer.hpp"
#include "host/learn/thread_pool.hpp"

namespace gaitlab::host {

struct ArsConfig {
  std::string version = "V2-t";     // "V1", "V2", "V1-t" or "V2-t"
  double step_size = 0.02;          // alpha
  double noise = 0.03;              // nu: perturbation scale of M +- nu*delta
  int directions = 16;              // N: directions sampled per iteration
  int top_directions = 8;           // b: best directions used by the -t variants (<= N; V1/V2 use all N)
  int max_episode_steps = 0;        // cut every rollout after this many steps; 0 = the env's own limit
  double reward_shift = 0.0;        // subtracted from every training reward (paper: 1 for Hopper/Walker/Ant)
  // Each training reward is clipped to [-reward_clip, reward_clip] before the shift; 0 = no clip. On
  // the walker the -100 of a fall otherwise swamps every difference between directions, and the
  // search settles on standing still.
  double reward_clip = 0.0;
  int eval_episodes = 1;            // unperturbed rollouts per iteration, reported as the iteration's return
  int checkpoint_every_iterations = 10;  // iterations between checkpoints (and one at the end)
};

// "walker" (alpha 0.02, nu 0.03, N 16, b 8, V2-t, reward_clip 1); anything else throws ConfigError.
ArsConfig ars_preset(const std::string& name);
// Overrides fields of base from j; unknown keys and bad values throw ConfigError naming "ars.<key>".
ArsConfig ars_config_from_json(const nlohmann::json& j, ArsConfig base);
nlohmann::json to_json(const ArsConfig& config);

struct ArsIterationStats {
  int64_t iteration = 0;       // index of the iteration just done, from 0
  double mean_return = 0.0;    // mean over the 2N perturbed rollouts (shifted rewards excluded)
  double max_return = 0.0;     // best perturbed rollout
  double sigma_r = 0.0;        // std of the 2b returns that scaled the step
  double step_norm = 0.0;      // Frobenius norm of the change to M
  double eval_return = 0.0;    // mean return of the updated policy over eval_episodes
  int64_t steps = 0;           // env steps this iteration (perturbed + evaluation)
  int64_t episodes = 0;        // rollouts this iteration
  int64_t falls = 0;           // fell steps over all rollouts
};

class Ars {
 public:
  Ars(const ArsConfig& config, int obs_dim, int action_dim, uint64_t seed);

  // One iteration: N directions, 2N rollouts on fresh envs from the factory (on the pool's workers;
  // the result does not depend on how many), the step on M, then the normaliser update (V2).
  ArsIterationStats iterate(const EnvFactory& factory, WorkerPool& pool);

  // clip(M * normalised obs, -1, 1) with the current M and statistics.
  std::vector<float> act(const std::vector<float>& obs) const;

  const Eigen::MatrixXd& weights() const { return m_; }
  const RunningNormalizer& normalizer() const { return normalizer_; }
  int64_t iterations() const { return iteration_; }
  const ArsConfig& config() const { return config_; }
  bool uses_normalizer() const;
  int top_count() const;
  // The state statistics a rollout normalises with, as they stand now (V1: zero mean, unit std).
  void frozen_statistics(Eigen::VectorXd& mean, Eigen::VectorXd& std_dev) const;

  nlohmann::json checkpoint() const;
  void restore(const nlohmann::json& state);  // same config and dims as the run that saved it
  // {"learner":"ars","version":..,"obs_dim":..,"action_dim":..,"weights":[[..]..],"obs_mean":[..],"obs_std":[..]}
  nlohmann::json policy() const;
  // Action of a saved policy (parses it each call: for one-off use; loops keep an ArsPolicy).
  static std::vector<float> policy_act(const nlohmann::json& policy, const std::vector<float>& obs);

 private:
  ArsConfig config_;
  int obs_dim_;
  int action_dim_;
  uint64_t seed_;
  Eigen::MatrixXd m_;  // action_dim x obs_dim
  RunningNormalizer normalizer_;
  int64_t iteration_ = 0;
};

// A saved ARS policy, for `hostd eval`.
class ArsPolicy {
 public:
  explicit ArsPolicy(const nlohmann::json& policy);  // throws ConfigError on a malformed policy
  std::vector<float> act(const std::vector<float>& obs) const;
  int obs_dim() const { return static_cast<int>(m_.cols()); }
  int action_dim() const { return static_cast<int>(m_.rows()); }

 private:
  Eigen::MatrixXd m_;
  Eigen::VectorXd mean_;
  Eigen::VectorXd std_;
};

// The loop: iterate until ctx.should_stop(total_steps, episodes, iterations); ctx.on_episode once
// per iteration (episode_return = evaluation return, extra = the iteration's metrics); checkpoint
// every config.checkpoint_every_iterations and at the end, policy at the end. The envs come from
// factory; threads <= 1 evaluates serially (same numbers either way).
void train_ars(const EnvFactory& factory, const ArsConfig& config, uint64_t seed, TrainContext& ctx, int threads,
               const nlohmann::json* resume = nullptr);

}  // namespace gaitlab::host
