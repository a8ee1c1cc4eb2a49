#pragma once
// The simulated tasks hostd runs in-process, as the env factory each learner trains and is judged
// on. One place, so `train`, `eval` and `compare` always agree on what a learner sees.
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include "host/app/train_config.hpp"
#include "host/env/env.hpp"
#include "host/learn/learner.hpp"

namespace gaitlab::host {

// DQN drives the walker through a fixed grid: every motor full back, off or full forward, 3^4 = 81
// actions (discretised_env.hpp).
constexpr int kWalkerDqnLevels = 3;

inline bool is_simulated_task(const std::string& task) { return is_walker_task(task) || is_hubo_task(task); }

// These need the emulator: in a hostd built without it (the Pi build, emulator_support.hpp) they
// throw ConfigError naming the task.

// The walker for neat, ars and ddpg; the walker on the 3-level grid for dqn. Throws ConfigError for
// a task that is not simulated in-process.
EnvFactory simulated_task_factory(const std::string& task, const std::string& learner);

// Runs config.learner's training loop on config.task's simulated envs (threads: parallel
// evaluations of neat and ars; cmac-q on the HUBO tasks runs on one), resuming from `resume_from`
// when given.
void train_simulated(const TrainConfig& config, uint64_t seed, TrainContext& ctx, int threads,
                     const nlohmann::json* resume_from = nullptr);

// `hostd bench walker-steps`: the `walker` task's raw simulation speed (bench_env_steps,
// host/learn/bench.hpp), one env at a time and kVelocityBatch stepped together, beside
// Gymnasium's BipedalWalker-v3 measured on this machine.
nlohmann::json bench_simulated_steps(double seconds);

// `hostd bench humanoid-steps`: the humanoid core's speed (sim/humanoid) on one core, HUBO's
// description (or `urdf`) swaying from foot to foot (0.06 rad, 2 s) at 1 kHz for about `seconds` of wall
// time. {"bench":"humanoid-steps","robot":..,"simulated_s_per_wall_s":..,"ticks_per_s":..,"dt":..,
// "simulated_s":..,"wall_s":..}.
nlohmann::json bench_humanoid_steps(double seconds, const std::optional<std::filesystem::path>& urdf);


}  // namespace gaitlab::host
