#include "host/app/tasks.hpp"

#include "host/config/config_error.hpp"
#include "host/env/discretised_env.hpp"
#include "host/env/walker_task.hpp"
#include "host/learn/bench.hpp"

namespace gaitlab::host {

EnvFactory simulated_task_factory(const std::string& task, const std::string& learner) {
  if (!is_simulated_task(task)) {
    throw ConfigError("task " + task + " runs on a robot or its emulator, not in-process");
  }
  if (learner == "dqn") return discretised_factory(walker_factory(), kWalkerDqnLevels);
  return walker_factory();
}

void train_simulated(const TrainConfig& config, uint64_t seed, TrainContext& ctx, int threads,
                     const nlohmann::json* resume_from) {
  const EnvFactory factory = simulated_task_factory(config.task, config.learner);
  if (config.learner == "neat") train_neat(factory, config.neat, seed, ctx, threads, resume_from);
  if (config.learner == "ars") train_ars(factory, config.ars, seed, ctx, threads, resume_from);
  if (config.learner == "ddpg") train_ddpg(*factory(seed), config.ddpg, seed, ctx, resume_from);
  if (config.learner == "dqn") train_dqn(*factory(seed), config.dqn, seed, ctx, resume_from);
}

nlohmann::json bench_simulated_steps(double seconds) { return bench_env_steps("walker-steps", walker_factory(), seconds); }

}  // namespace gaitlab::host
