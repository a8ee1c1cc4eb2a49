#pragma once
// Every `hostd bench` benchmark, in one place; each returns the one JSON object the command prints.
// Their names and keys are a contract (README's table of measured speeds): extend, never rename.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/env/env.hpp"
#include "host/learn/ars.hpp"
#include "host/learn/neat.hpp"

namespace gaitlab::host {

// `hostd bench dqn-update`: DQN gradient steps for about `seconds` of wall time: the seed-002
// network (6-24-18-14-12), batch 64 sampled from a 100 000-transition buffer of random transitions,
// Adam, Smooth L1, a target network synced every 500 updates - the per-update work of a PyTorch DQN.
// {"bench":"dqn-update","updates_per_s":..,"updates":..,"seconds":..,"batch":64,"buffer":100000,
//  "network":"6-24-18-14-12"}.
// The median of a bench's per-seed counts (0 for none): the middle one, or the mean of the two.
template <typename T>
double median_of(std::vector<T> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 == 1 ? static_cast<double>(v[m]) : 0.5 * (static_cast<double>(v[m - 1]) + static_cast<double>(v[m]));
}

nlohmann::json bench_dqn_update(double seconds);

// `hostd bench walker-steps` (name "walker-steps", the walker's factory): an env's raw speed under
// uniform random actions, resets included, for about `seconds`; `_all` runs one env per hardware
// thread and sums. {"bench":name,"steps_per_s_single":..,"steps_per_s_all":..,"threads":..,
// "seconds":..}. With lockstep_envs > 0, the same again with that many envs per thread stepped
// together (step_together, as ARS steps its rollouts), counting every env's steps:
// "lockstep_envs", "lockstep_steps_per_s_single", "lockstep_steps_per_s_all".
nlohmann::json bench_env_steps(const std::string& name, const EnvFactory& factory, double seconds,
                               int lockstep_envs = 0);

// `hostd bench neat-xor`: the paper's XOR, fitness (4 - sum|error|)^2, solved when all four outputs
// are within 0.5, generations from 1, give up after max_generations (200). Seeds 1..seeds.
// {"bench":"neat-xor","solved","seeds","generations_median","generations_worst",
//  "evaluations_median","evaluations_per_s","wall_s"}
nlohmann::json bench_neat_xor(int seeds, int threads, int max_generations = 200);

// One XOR run; returns the generation (from 1) that produced a solution, or 0 if none.
int neat_xor_run(const NeatConfig& config, uint64_t seed, int threads, int max_generations,
                 int64_t* evaluations = nullptr);

struct ArsBenchOptions {
  double minutes = 20.0;     // wall-time budget
  double target = 300.0;     // mean evaluation return that ends the benchmark
  int eval_episodes = 20;    // episodes of each benchmark evaluation
  int check_every = 25;      // iterations between evaluations even when no single return hit the target
  int threads = 1;
  uint64_t seed = 1;
  FILE* progress = nullptr;  // a line per evaluation, when set
};

// `hostd bench ars-walker`: trains with config until a benchmark evaluation (opts.eval_episodes
// episodes on fixed held-out seeds) has a mean >= opts.target, or opts.minutes pass. An evaluation
// runs whenever an iteration's own evaluation return reaches the target, and every check_every
// iterations. {"bench":"ars-walker","reached","eval_return","eval_std","eval_episodes","episodes",
// "iterations","steps","wall_s","best_at_wall_s","threads","seed","minutes","target","config"}; without
// reaching the target, eval_return is the best evaluation's mean and episodes/steps/wall_s the totals.
nlohmann::json bench_ars(const EnvFactory& factory, const ArsConfig& config, const ArsBenchOptions& opts);

}  // namespace gaitlab::host
