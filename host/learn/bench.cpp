// The benchmarks behind `hostd bench`, each timing a learner's or an env's own public interface.
#include "host/learn/bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "host/learn/dqn.hpp"
#include "host/env/lockstep.hpp"
#include "host/learn/evaluate.hpp"
#include "host/learn/rng.hpp"
#include "host/learn/thread_pool.hpp"

namespace gaitlab::host {

// ---------------------------------------------------------------------------------------------
// DQN updates
// ---------------------------------------------------------------------------------------------

nlohmann::json bench_dqn_update(double seconds) {
  constexpr int kObsDim = 6;
  constexpr int kActions = 12;
  constexpr int kBatch = 64;
  constexpr int kBuffer = 100000;
  constexpr int kTargetSyncEvery = 500;  // updates
  constexpr int kClockEvery = 64;        // updates between clock reads

  DqnConfig config = dqn_preset("seed002");
  config.batch_size = kBatch;
  config.buffer_size = kBuffer;
  config.learning_starts = kBuffer + 1;  // filling must not train
  Dqn agent(config, kObsDim, kActions, 12345);

  Rng rng = make_rng(777);
  std::vector<float> obs(kObsDim);
  std::vector<float> next_obs(kObsDim);
  for (int i = 0; i < kBuffer; ++i) {
    // Accelerometer-like states (x, y, z, -x, -y, -z) in g, as seed 002 feeds the network.
    for (int k = 0; k < 3; ++k) {
      obs[static_cast<size_t>(k)] = static_cast<float>(4.0 * uniform01(rng) - 2.0);
      next_obs[static_cast<size_t>(k)] = static_cast<float>(4.0 * uniform01(rng) - 2.0);
      obs[static_cast<size_t>(k) + 3] = -obs[static_cast<size_t>(k)];
      next_obs[static_cast<size_t>(k) + 3] = -next_obs[static_cast<size_t>(k)];
    }
    const int action = static_cast<int>(uniform_index(rng, kActions));
    agent.replay().add(obs, action, static_cast<float>(uniform_symmetric(rng)), next_obs, uniform01(rng) < 0.01);
  }

  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto budget = std::chrono::duration<double>(seconds);
  int64_t updates = 0;
  volatile float sink = 0.0f;  // keeps the loss computation observable
  while (true) {
    for (int i = 0; i < kClockEvery; ++i) {
      sink = sink + agent.update_once();
      if (++updates % kTargetSyncEvery == 0) agent.sync_target();
    }
    if (Clock::now() - start >= budget) break;
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  return {{"bench", "dqn-update"},
          {"updates_per_s", static_cast<double>(updates) / elapsed},
          {"updates", updates},
          {"seconds", elapsed},
          {"batch", kBatch},
          {"buffer", kBuffer},
          {"network", "6-24-18-14-12"}};
}

// ---------------------------------------------------------------------------------------------
// An env's steps per second
// ---------------------------------------------------------------------------------------------

namespace {

struct StepCount {
  int64_t steps = 0;
  double seconds = 0.0;
};

StepCount random_steps(const EnvFactory& factory, double seconds, uint64_t seed) {
  constexpr int kClockEvery = 32;  // steps between clock reads
  const std::unique_ptr<Env> env = factory(seed);
  const EnvSpec spec = env->spec();
  Rng rng = make_rng(seed);
  std::vector<float> action(static_cast<size_t>(spec.action_dim));
  env->reset();
  const auto t0 = std::chrono::steady_clock::now();
  const auto deadline = t0 + std::chrono::duration<double>(seconds);
  StepCount c;
  while (true) {
    for (int k = 0; k < kClockEvery; ++k) {
      StepResult r;
      if (spec.action_dim > 0) {
        for (float& a : action) a = static_cast<float>(uniform_symmetric(rng));
        r = env->step(action);
      } else {
        r = env->step(static_cast<int>(uniform_index(rng, spec.action_count)));
      }
      ++c.steps;
      if (r.terminated || r.truncated) env->reset();
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      c.seconds = std::chrono::duration<double>(now - t0).count();
      return c;
    }
  }
}

// `envs` envs from the factory stepped together (step_together) under uniform random actions,
// each reset when its episode ends.
StepCount random_steps_together(const EnvFactory& factory, double seconds, uint64_t seed, int envs) {
  constexpr int kClockEvery = 4;  // lockstep steps between clock reads
  std::vector<std::unique_ptr<Env>> owned;
  std::vector<Env*> batch;
  for (int i = 0; i < envs; ++i) {
    owned.push_back(factory(seed + static_cast<uint64_t>(i)));
    owned.back()->reset();
    batch.push_back(owned.back().get());
  }
  const EnvSpec spec = owned.front()->spec();
  if (spec.action_dim <= 0) throw std::invalid_argument("bench: lockstep stepping needs a continuous-action task");
  Rng rng = make_rng(seed);
  std::vector<std::vector<float>> actions(batch.size(), std::vector<float>(static_cast<size_t>(spec.action_dim)));
  std::vector<StepResult> results(batch.size());
  const auto t0 = std::chrono::steady_clock::now();
  const auto deadline = t0 + std::chrono::duration<double>(seconds);
  StepCount c;
  while (true) {
    for (int k = 0; k < kClockEvery; ++k) {
      for (auto& action : actions) {
        for (float& a : action) a = static_cast<float>(uniform_symmetric(rng));
      }
      step_together(batch, actions, results);
      c.steps += static_cast<int64_t>(batch.size());
      for (size_t i = 0; i < batch.size(); ++i) {
        if (results[i].terminated || results[i].truncated) batch[i]->reset();
      }
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      c.seconds = std::chrono::duration<double>(now - t0).count();
      return c;
    }
  }
}

// One measurement on this thread, and one per hardware thread at once, summed.
template <typename Measure>
std::pair<double, double> single_and_all(Measure measure) {
  const StepCount single = measure(1);
  const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  std::vector<StepCount> counts(threads);
  std::vector<std::thread> pool;
  for (unsigned i = 0; i < threads; ++i) {
    pool.emplace_back([&counts, &measure, i] { counts[i] = measure(100 + 1000 * static_cast<uint64_t>(i)); });
  }
  for (auto& t : pool) t.join();
  double all = 0.0;
  for (const auto& c : counts) all += static_cast<double>(c.steps) / c.seconds;
  return {static_cast<double>(single.steps) / single.seconds, all};
}

}  // namespace

nlohmann::json bench_env_steps(const std::string& name, const EnvFactory& factory, double seconds, int lockstep_envs) {
  if (!(seconds > 0)) throw std::invalid_argument("bench " + name + ": seconds must be > 0");
  const auto [single, all] = single_and_all([&](uint64_t seed) { return random_steps(factory, seconds, seed); });
  nlohmann::json j = {{"bench", name},
                      {"steps_per_s_single", single},
                      {"steps_per_s_all", all},
                      {"threads", std::max(1u, std::thread::hardware_concurrency())},
                      {"seconds", seconds}};
  if (lockstep_envs > 0) {
    const auto [lock_single, lock_all] = single_and_all(
        [&](uint64_t seed) { return random_steps_together(factory, seconds, seed, lockstep_envs); });
    j["lockstep_envs"] = lockstep_envs;
    j["lockstep_steps_per_s_single"] = lock_single;
    j["lockstep_steps_per_s_all"] = lock_all;
  }
  return j;
}

// ---------------------------------------------------------------------------------------------
// NEAT on XOR
// ---------------------------------------------------------------------------------------------

int neat_xor_run(const NeatConfig& config, uint64_t seed, int threads, int max_generations, int64_t* evaluations) {
  static const double kCases[4][3] = {{0, 0, 0}, {0, 1, 1}, {1, 0, 1}, {1, 1, 0}};
  Neat neat(config, 2, 1, seed);
  WorkerPool pool(threads);
  for (int gen = 1; gen <= max_generations; ++gen) {
    std::vector<char> solved(neat.population().size(), 0);
    const GenerationStats g = neat.epoch(
        [&](NeatNetwork& net, size_t i) {
          double error = 0.0;
          bool all = true;
          for (const auto& c : kCases) {
            const double out = net.activate({c[0], c[1]})[0];
            error += std::abs(out - c[2]);
            all = all && std::abs(out - c[2]) < 0.5;
          }
          solved[i] = all ? 1 : 0;
          return (4.0 - error) * (4.0 - error);
        },
        pool);
    if (evaluations != nullptr) *evaluations = g.evaluations;
    if (std::any_of(solved.begin(), solved.end(), [](char s) { return s != 0; })) return g.generation;
  }
  return 0;
}

nlohmann::json bench_neat_xor(int seeds, int threads, int max_generations) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<int> generations;
  std::vector<int64_t> evaluations;
  int solved = 0;
  int64_t total_evaluations = 0;
  for (int s = 1; s <= seeds; ++s) {
    int64_t evals = 0;
    const int gen = neat_xor_run(neat_preset("xor"), static_cast<uint64_t>(s), threads, max_generations, &evals);
    total_evaluations += evals;
    if (gen > 0) ++solved;
    // An unsolved seed counts as the budget, so the median never flatters a failure.
    generations.push_back(gen > 0 ? gen : max_generations);
    evaluations.push_back(evals);
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return {{"bench", "neat-xor"},
          {"solved", solved},
          {"seeds", seeds},
          {"generations_median", median_of(generations)},
          {"generations_worst", generations.empty() ? 0 : *std::max_element(generations.begin(), generations.end())},
          {"evaluations_median", median_of(evaluations)},
          {"evaluations_per_s", wall_s > 0.0 ? static_cast<double>(total_evaluations) / wall_s : 0.0},
          {"wall_s", wall_s}};
}

// ---------------------------------------------------------------------------------------------
// ARS on the walker
// ---------------------------------------------------------------------------------------------

nlohmann::json bench_ars(const EnvFactory& factory, const ArsConfig& config, const ArsBenchOptions& opts) {
  if (!(opts.minutes > 0)) throw ConfigError("bench ars-walker: --minutes " + std::to_string(opts.minutes) + " is not > 0");
  const auto start = std::chrono::steady_clock::now();
  auto wall_s = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  const EnvSpec spec = factory(opts.seed)->spec();
  Ars agent(config, spec.obs_dim, spec.action_dim, opts.seed);
  WorkerPool pool(opts.threads);
  // Held-out terrains, the same for every evaluation of the run, so evaluations compare like with like.
  const uint64_t eval_seed = mix_seed(opts.seed, 0xE7A15EEDull);
  int64_t episodes = 0;
  int64_t steps = 0;
  bool reached = false;
  EvalSummary best;
  best.mean_return = -1e300;
  double best_at = 0.0;
  auto evaluate = [&] {
    const ArsPolicy policy(agent.policy());
    const EvalSummary eval = evaluate_episodes(
        factory,
        [&policy] { return [&policy](Env& env, const std::vector<float>& obs) { return env.step(policy.act(obs)); }; },
        opts.eval_episodes, eval_seed, pool);
    if (eval.mean_return > best.mean_return) {
      best = eval;
      best_at = wall_s();
    }
    reached = eval.mean_return >= opts.target;
    if (opts.progress) {
      std::fprintf(opts.progress, "ars-walker: iteration %lld episodes %lld eval %.1f +- %.1f (best %.1f) wall %.0f s\n",
                   static_cast<long long>(agent.iterations()), static_cast<long long>(episodes), eval.mean_return,
                   eval.std_return, best.mean_return, wall_s());
      std::fflush(opts.progress);
    }
  };
  int64_t evaluated_at = -1;
  while (!reached && wall_s() < opts.minutes * 60.0) {
    const ArsIterationStats it = agent.iterate(factory, pool);
    episodes += it.episodes;
    steps += it.steps;
    const bool promising = config.eval_episodes > 0 && it.eval_return >= opts.target;
    if (!promising && agent.iterations() % opts.check_every != 0) continue;
    evaluate();
    evaluated_at = agent.iterations();
  }
  // Out of time: the policy as it ends counts too, so a short budget still reports a real return.
  if (!reached && evaluated_at != agent.iterations()) evaluate();
  return {{"bench", "ars-walker"},
          {"reached", reached},
          {"eval_return", best.episodes > 0 ? best.mean_return : 0.0},
          {"eval_std", best.std_return},
          {"eval_episodes", opts.eval_episodes},
          {"episodes", episodes},
          {"iterations", agent.iterations()},
          {"steps", steps},
          {"wall_s", reached ? best_at : wall_s()},
          {"best_at_wall_s", best_at},
          {"threads", pool.threads()},
          {"seed", opts.seed},
          {"minutes", opts.minutes},
          {"target", opts.target},
          {"config", to_json(config)}};
}

}  // namespace gaitlab::host
