#pragma once
// The effective configuration of a run: preset, then the config file, then command-line flags. It is
// written to runs/<id>/config.json whole, so a run can be resumed or repeated from that file alone.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "host/env/mega_balance.hpp"
#include "host/learn/dqn.hpp"

namespace gaitlab::host {

struct TrainConfig {
  std::string robot = "mega";
  std::string learner = "dqn";
  std::string task = "mega-balance";
  std::string preset = "seed002";
  MegaBalanceConfig task_config;
  DqnConfig dqn;
};

// Reads a config file: {"preset": "...", "task": {...}, "dqn": {...}}. `preset_override` (from
// --preset) wins over the file's. Throws ConfigError naming the file, the key and the value.
TrainConfig load_train_config(const std::optional<std::filesystem::path>& file,
                              const std::optional<std::string>& preset_override);

nlohmann::json to_json(const TrainConfig& c);
// The inverse, for --resume: the run's own config.json.
TrainConfig train_config_from_json(const nlohmann::json& j);

}  // namespace gaitlab::host
