#include "host/app/tasks.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "host/config/config_error.hpp"
#include "host/env/discretised_env.hpp"
#include "host/app/hubo_runs.hpp"
#include "host/env/walker_task.hpp"
#include "host/learn/bench.hpp"
#include "sim/humanoid/humanoid_model.hpp"
#include "sim/box2d_walker/b23/lanes.hpp"

namespace gaitlab::host {

EnvFactory simulated_task_factory(const std::string& task, const std::string& learner) {
  if (!is_walker_task(task)) {
    throw ConfigError("task " + task + " has no env factory: it runs on a robot or its emulator, or (hubo-*) with cmac-q");
  }
  const EnvFactory walker = task == "walker" ? walker_factory() : ode_walker_factory();
  if (learner == "dqn") return discretised_factory(walker, kWalkerDqnLevels);
  return walker;
}

void train_simulated(const TrainConfig& config, uint64_t seed, TrainContext& ctx, int threads,
                     const nlohmann::json* resume_from) {
  if (config.learner == "cmac-q") {
    train_hubo(config, seed, ctx, resume_from);
    return;
  }
  const EnvFactory factory = simulated_task_factory(config.task, config.learner);
  if (config.learner == "neat") train_neat(factory, config.neat, seed, ctx, threads, resume_from);
  if (config.learner == "ars") train_ars(factory, config.ars, seed, ctx, threads, resume_from);
  if (config.learner == "ddpg") train_ddpg(*factory(seed), config.ddpg, seed, ctx, resume_from);
  if (config.learner == "dqn") train_dqn(*factory(seed), config.dqn, seed, ctx, resume_from);
}

nlohmann::json bench_simulated_steps(double seconds) {
  // Gymnasium 1.4.0's BipedalWalker-v3 (pybox2d 2.3.10) with random actions ran 4 200-7 000 steps/s
  // on one core of this machine (issue 12). Gymnasium is not installable here; where it is,
  // tools/bench-gymnasium-walker measures it and `--peer` adds that figure (run_bench).
  constexpr double kGymnasiumLow = 4200, kGymnasiumHigh = 7000;
  // As many walkers as sweep_together takes at once: what ARS steps per worker.
  constexpr int kLockstepEnvs = sim::b23::kVelocityBatch;
  nlohmann::json j = bench_env_steps("walker-steps", walker_factory(), seconds, kLockstepEnvs);
  const double single = j.at("steps_per_s_single").get<double>();
  const double lockstep = j.at("lockstep_steps_per_s_single").get<double>();
  j["task"] = "walker";
  j["gymnasium_steps_per_s"] = {kGymnasiumLow, kGymnasiumHigh};
  j["ratio_to_gymnasium"] = {single / kGymnasiumHigh, single / kGymnasiumLow};
  j["thread_scaling"] = j.at("steps_per_s_all").get<double>() / single;
  j["lockstep_ratio_to_gymnasium"] = {lockstep / kGymnasiumHigh, lockstep / kGymnasiumLow};
  j["lockstep_thread_scaling"] = j.at("lockstep_steps_per_s_all").get<double>() / lockstep;
  return j;
}

nlohmann::json bench_humanoid_steps(double seconds, const std::optional<std::filesystem::path>& urdf) {
  if (!(seconds > 0)) throw ConfigError("bench humanoid-steps: --seconds " + std::to_string(seconds) + " must be > 0");
  const std::filesystem::path path = urdf ? *urdf : std::filesystem::path(GAITLAB_HUMANOID_MODELS_DIR) / "hubo.urdf";
  sim::HumanoidDescription description;
  try {
    description = sim::HumanoidDescription::from_urdf_file(path);
  } catch (const sim::DescriptionError& e) {
    throw ConfigError(std::string("bench humanoid-steps: ") + e.what());
  }
  sim::HumanoidModel model(description);
  // Sway from foot to foot (hip and ankle roll together, so the soles stay flat): the load moves
  // from one foot to the other and back, as in walking.
  constexpr double kSway = 0.06, kPeriod = 2.0;  // rad, s: a sway cycle is two steps
  sim::JointVector q{};
  constexpr int kClockEvery = 100;
  const auto t0 = std::chrono::steady_clock::now();
  const auto deadline = t0 + std::chrono::duration<double>(seconds);
  int64_t ticks = 0;
  double wall = 0.0;
  while (true) {
    for (int k = 0; k < kClockEvery; ++k) {
      const double s = kSway * std::sin(2 * M_PI * model.time() / kPeriod);
      for (int side = 0; side < sim::kLegs; ++side) {
        q[static_cast<size_t>(sim::kLegJoints * side + sim::kHipRoll)] = s;
        q[static_cast<size_t>(sim::kLegJoints * side + sim::kAnkleRoll)] = -s;
      }
      model.set_targets(q);
      model.step();
      ++ticks;
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      wall = std::chrono::duration<double>(now - t0).count();
      break;
    }
  }
  return {{"bench", "humanoid-steps"},
          {"robot", description.robot_name},
          {"urdf", path.string()},
          {"dt", model.config().dt},
          {"ticks_per_s", static_cast<double>(ticks) / wall},
          {"simulated_s", model.time()},
          {"wall_s", wall},
          {"simulated_s_per_wall_s", model.time() / wall},
          {"fell", model.torso_contact()}};
}

}  // namespace gaitlab::host
