#include "host/env/walker_task.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>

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

namespace {

struct BenchCount {
  long steps = 0;
  double seconds = 0.0;
};

BenchCount run_random_walker(double seconds, uint64_t seed) {
  WalkerTask task(seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> action(4);
  task.reset();
  const auto t0 = std::chrono::steady_clock::now();
  const auto deadline = t0 + std::chrono::duration<double>(seconds);
  BenchCount c;
  while (true) {
    for (int k = 0; k < 32; ++k) {
      for (float& a : action) a = u(rng);
      const StepResult r = task.step(action);
      ++c.steps;
      if (r.terminated || r.truncated) task.reset();
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      c.seconds = std::chrono::duration<double>(now - t0).count();
      return c;
    }
  }
}

}  // namespace

nlohmann::json bench_walker_steps(double seconds) {
  if (!(seconds > 0)) throw std::invalid_argument("bench walker-steps: seconds must be > 0");
  const BenchCount single = run_random_walker(seconds, 1);
  const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  std::vector<BenchCount> counts(threads);
  std::vector<std::thread> pool;
  for (unsigned i = 0; i < threads; ++i) {
    pool.emplace_back([&counts, i, seconds] { counts[i] = run_random_walker(seconds, 100 + i); });
  }
  for (auto& t : pool) t.join();
  double all = 0.0;
  for (const auto& c : counts) all += static_cast<double>(c.steps) / c.seconds;
  return {{"bench", "walker-steps"},
          {"steps_per_s_single", static_cast<double>(single.steps) / single.seconds},
          {"steps_per_s_all", all},
          {"threads", threads},
          {"seconds", seconds}};
}

}  // namespace gaitlab::host
