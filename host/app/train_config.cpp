#include "host/app/train_config.hpp"

#include <algorithm>

#include "host/learn/cmac_q.hpp"
#include "host/config/config_error.hpp"
#include "host/config/json_file.hpp"

namespace gaitlab::host {

namespace {

void require_member(const std::string& key, const nlohmann::json& v, const std::vector<std::string>& known) {
  if (!v.is_string() || std::find(known.begin(), known.end(), v.get<std::string>()) == known.end()) {
    throw ConfigError("config." + key + ": " + excerpt(v.dump()) + " is not one of " + joined(known));
  }
}

TrainConfig from_json(const nlohmann::json& j, const std::optional<std::string>& preset_override,
                      const std::string& learner, const std::string& task) {
  if (!j.is_object()) throw ConfigError("config: " + excerpt(j.dump()) + " is not a JSON object");
  std::vector<std::string> known_keys = {"preset", "robot", "learner", "task_name", "task"};
  known_keys.insert(known_keys.end(), kLearners.begin(), kLearners.end());
  for (const auto& [key, value] : j.items()) {
    if (std::find(known_keys.begin(), known_keys.end(), key) == known_keys.end()) {
      throw ConfigError("config." + excerpt(key) + ": unknown key (value " + excerpt(value.dump()) + "); known: " +
                        joined(known_keys));
    }
  }
  require_member("learner", nlohmann::json(learner), kLearners);
  require_member("task_name", nlohmann::json(task), kTasks);
  if (j.contains("robot")) require_member("robot", j["robot"], kRobots);
  if (j.contains("learner") && j["learner"] != learner) {
    throw ConfigError("config.learner: " + excerpt(j["learner"].dump()) + " disagrees with --learner " + learner);
  }

  TrainConfig c;
  c.learner = learner;
  c.task = task;
  c.preset = default_preset(learner, task);
  if (j.contains("preset")) {
    if (!j["preset"].is_string()) throw ConfigError("config.preset: " + excerpt(j["preset"].dump()) + " is not a string");
    c.preset = j["preset"].get<std::string>();
  }
  if (preset_override) c.preset = *preset_override;
  // Only the chosen learner's preset is resolved: a preset name means nothing to the others.
  if (learner == "dqn") c.dqn = dqn_preset(c.preset);
  if (learner == "neat") c.neat = neat_preset(c.preset);
  if (learner == "ars") c.ars = ars_preset(c.preset);
  if (learner == "ddpg") c.ddpg = ddpg_preset(c.preset);
  if (j.contains("dqn")) c.dqn = dqn_config_from_json(j["dqn"], c.dqn);
  if (j.contains("neat")) c.neat = neat_config_from_json(j["neat"], c.neat);
  if (j.contains("ars")) c.ars = ars_config_from_json(j["ars"], c.ars);
  if (j.contains("ddpg")) c.ddpg = ddpg_config_from_json(j["ddpg"], c.ddpg);
  if (j.contains("robot")) c.robot = j["robot"].get<std::string>();
  if (task == "mega-balance") c.mega_balance = mega_balance_preset(c.preset);
  if (task == "hubo-forward") c.hubo.step_length_m = 0.15;
  if (is_hubo_task(task) && j.contains("task")) c.hubo = hubo_task_config_from_json(j["task"], c.hubo);
  // The preset follows the step length (the seed's Table 6 or 7), so it is resolved after the task.
  if (learner == "cmac-q") c.cmac_q = cmac_q_preset(c.preset, task, c.hubo.step_length_m);
  if (j.contains("cmac-q")) c.cmac_q = cmac_q_config_from_json(j["cmac-q"], c.cmac_q);
  if (j.contains("task")) {
    if (task == "mega-balance") {
      c.mega_balance = mega_balance_config_from_json(j["task"], c.mega_balance);
    } else if (task == "brat-walk") {
      c.brat_walk = brat_walk_config_from_json(j["task"], c.brat_walk);
    } else if (is_hubo_task(task)) {
      // read above, before the preset
    } else {
      throw ConfigError("config.task: task " + task + " has no settings (value " + excerpt(j["task"].dump()) + ")");
    }
  }
  return c;
}

}  // namespace

std::string default_preset(const std::string& learner, const std::string& task) {
  if (learner == "dqn") return is_walker_task(task) ? "walker" : "seed002";
  if (learner == "neat") return "seed004";
  if (learner == "cmac-q") return "seed000";
  return "walker";
}

TrainConfig load_train_config(const std::optional<std::filesystem::path>& file,
                              const std::optional<std::string>& preset_override, const std::string& learner,
                              const std::string& task) {
  if (!file) return from_json(nlohmann::json::object(), preset_override, learner, task);
  const nlohmann::json j = read_json_file(*file, "config file");
  try {
    return from_json(j, preset_override, learner, task);
  } catch (const ConfigError& e) {
    throw ConfigError("config file " + excerpt(file->string()) + ": " + e.what());
  }
}

nlohmann::json to_json(const TrainConfig& c) {
  nlohmann::json j = {{"robot", c.robot}, {"task_name", c.task}, {"learner", c.learner}, {"preset", c.preset}};
  if (c.task == "mega-balance") j["task"] = to_json(c.mega_balance);
  if (c.task == "brat-walk") j["task"] = to_json(c.brat_walk);
  if (is_hubo_task(c.task)) j["task"] = to_json(c.hubo);
  if (c.learner == "cmac-q") j["cmac-q"] = to_json(c.cmac_q);
  if (c.learner == "dqn") j["dqn"] = to_json(c.dqn);
  if (c.learner == "neat") j["neat"] = to_json(c.neat);
  if (c.learner == "ars") j["ars"] = to_json(c.ars);
  if (c.learner == "ddpg") j["ddpg"] = to_json(c.ddpg);
  return j;
}

TrainConfig train_config_from_json(const nlohmann::json& j) {
  // Checked before erase() and value(), which throw json's own errors on other shapes.
  if (!j.is_object()) throw ConfigError("config: " + j.dump() + " is not a JSON object");
  if (j.contains("learner")) require_member("learner", j["learner"], kLearners);
  if (j.contains("task_name")) require_member("task_name", j["task_name"], kTasks);
  nlohmann::json copy = j;
  copy.erase("run");
  const std::string learner = copy.value("learner", "dqn");
  const std::string task = copy.value("task_name", "mega-balance");
  // A run saved before a task key existed ran without it: its resume and eval keep that task.
  if (task == "mega-balance" && copy.contains("task") && copy["task"].is_object()) {
    nlohmann::json& t = copy["task"];
    if (!t.contains("action_ms")) t["action_ms"] = 0;  // answered as soon as the move ended
    if (!t.contains("reward_undo")) t["reward_undo"] = t.value("reward_in_range", MegaBalanceConfig{}.reward_in_range);
  }
  return from_json(copy, std::nullopt, learner, task);
}

}  // namespace gaitlab::host
