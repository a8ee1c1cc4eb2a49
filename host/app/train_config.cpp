#include "host/app/train_config.hpp"

#include <fstream>

#include "host/config/config_error.hpp"

namespace gaitlab::host {

namespace {

TrainConfig from_json_with_preset(const nlohmann::json& j, const std::optional<std::string>& preset_override) {
  if (!j.is_object()) throw ConfigError("config: " + j.dump() + " is not a JSON object");
  for (const auto& [key, value] : j.items()) {
    if (key != "preset" && key != "task" && key != "dqn" && key != "robot" && key != "learner") {
      throw ConfigError("config." + key + ": unknown key (value " + value.dump() +
                        "); known: preset, robot, learner, task, dqn");
    }
  }
  TrainConfig c;
  if (j.contains("robot")) {
    if (!j["robot"].is_string() || j["robot"] != "mega") {
      throw ConfigError("config.robot: " + j["robot"].dump() + " is not a known robot (mega)");
    }
  }
  if (j.contains("learner")) {
    if (!j["learner"].is_string() || j["learner"] != "dqn") {
      throw ConfigError("config.learner: " + j["learner"].dump() + " is not a known learner (dqn)");
    }
  }
  if (j.contains("preset")) {
    if (!j["preset"].is_string()) throw ConfigError("config.preset: " + j["preset"].dump() + " is not a string");
    c.preset = j["preset"].get<std::string>();
  }
  if (preset_override) c.preset = *preset_override;
  c.dqn = dqn_preset(c.preset);
  if (j.contains("dqn")) c.dqn = dqn_config_from_json(j["dqn"], c.dqn);
  if (j.contains("task")) c.task_config = mega_balance_config_from_json(j["task"], c.task_config);
  return c;
}

}  // namespace

TrainConfig load_train_config(const std::optional<std::filesystem::path>& file,
                              const std::optional<std::string>& preset_override) {
  if (!file) return from_json_with_preset(nlohmann::json::object(), preset_override);
  std::ifstream in(*file);
  if (!in) throw ConfigError("config file " + file->string() + ": cannot be read");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw ConfigError("config file " + file->string() + ": not valid JSON (" + e.what() + ")");
  }
  try {
    return from_json_with_preset(j, preset_override);
  } catch (const ConfigError& e) {
    throw ConfigError("config file " + file->string() + ": " + e.what());
  }
}

nlohmann::json to_json(const TrainConfig& c) {
  return {{"robot", c.robot},
          {"learner", c.learner},
          {"preset", c.preset},
          {"task", to_json(c.task_config)},
          {"dqn", to_json(c.dqn)}};
}

TrainConfig train_config_from_json(const nlohmann::json& j) {
  nlohmann::json copy = j;
  copy.erase("run");
  return from_json_with_preset(copy, std::nullopt);
}

}  // namespace gaitlab::host
