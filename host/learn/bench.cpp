#include "host/learn/bench.hpp"

#include <chrono>
#include <vector>

#include "host/learn/dqn.hpp"

namespace gaitlab::host {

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
    agent.replay().add(obs, action, static_cast<float>(2.0 * uniform01(rng) - 1.0), next_obs, uniform01(rng) < 0.01);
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

}  // namespace gaitlab::host
