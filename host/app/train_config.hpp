#pragma once
// The effective configuration of a run: the learner's preset, then the config file, then command-line
// flags. It is written to runs/<id>/config.json whole, so a run can be resumed or repeated from that
// file alone.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "host/env/brat_walk.hpp"
#include "host/env/hubo_task.hpp"
#include "host/env/mega_balance.hpp"
#include "host/learn/ars.hpp"
#include "host/learn/cmac_q.hpp"
#include "host/learn/ddpg.hpp"
#include "host/learn/dqn.hpp"
#include "host/learn/neat.hpp"

namespace gaitlab::host {

// Tasks and learners hostd knows, in the order --help lists them.
inline const std::vector<std::string> kRobots = {"mega", "brat"};
inline const std::vector<std::string> kTasks = {"mega-balance", "walker", "walker-ode", "brat-walk", "hubo-step", "hubo-forward"};
// "walker": BipedalWalker-v3 on Box2D; "walker-ode": our gentler ODE model of it (host/env/walker_task.hpp).
inline bool is_walker_task(const std::string& task) { return task == "walker" || task == "walker-ode"; }
// "hubo-step", "hubo-forward": seed 000 on HUBO in ODE (host/env/hubo_task.hpp), learner cmac-q only.
inline bool is_hubo_task(const std::string& task) { return task == "hubo-step" || task == "hubo-forward"; }
inline const std::vector<std::string> kLearners = {"dqn", "neat", "ars", "ddpg", "cmac-q"};
inline const std::vector<std::string> kBenchmarks = {"dqn-update", "walker-steps", "neat-xor", "ars-walker",
                                                     "humanoid-steps", "hubo-trials"};

struct TrainConfig {
  std::string robot = "mega";
  std::string task = "mega-balance";
  std::string learner = "dqn";
  std::string preset;  // the learner's preset; empty until resolved (default_preset)
  MegaBalanceConfig mega_balance;
  BratWalkConfig brat_walk;
  DqnConfig dqn;
  NeatConfig neat;
  ArsConfig ars;
  DdpgConfig ddpg;
  HuboTaskConfig hubo;  // hubo-forward's step_length_m defaults to 0.15
  CmacQConfig cmac_q;
};

// dqn: seed002 (walker on the walker), neat: seed004, ars: walker, ddpg: walker, cmac-q: seed000.
std::string default_preset(const std::string& learner, const std::string& task);

// Reads a config file: {"preset": "...", "task": {...mega-balance...}, "<learner>": {...}} for the
// given learner and task. `preset_override` (from --preset) wins over the file's. Throws ConfigError
// naming the file, the key and the value.
TrainConfig load_train_config(const std::optional<std::filesystem::path>& file,
                              const std::optional<std::string>& preset_override, const std::string& learner,
                              const std::string& task);

nlohmann::json to_json(const TrainConfig& c);
// The inverse, for --resume and eval: the run's own config.json.
TrainConfig train_config_from_json(const nlohmann::json& j);

}  // namespace gaitlab::host
