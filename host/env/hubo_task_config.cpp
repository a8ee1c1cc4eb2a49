#include "host/env/hubo_task_config.hpp"

#include <algorithm>

#include "host/config/config_fields.hpp"

namespace gaitlab::host {
namespace {

// An action grid: the values a learner picks from, in order.
ConfigFields<HuboTaskConfig>::Setter grid_setter(const std::string& key, std::vector<double> HuboTaskConfig::*field,
                                                 const std::string& unit) {
  return [key, field, unit](HuboTaskConfig& c, const nlohmann::json& v) {
    if (!v.is_array() || !std::all_of(v.begin(), v.end(), [](const nlohmann::json& x) { return x.is_number(); })) {
      config_bad_value("task", key, v, "is not an array of numbers (" + unit + ")");
    }
    c.*field = v.get<std::vector<double>>();
  };
}

const ConfigFields<HuboTaskConfig>& hubo_fields() {
  using namespace config_range;
  static const ConfigFields<HuboTaskConfig> fields =
      ConfigFields<HuboTaskConfig>("task")
          .number(
              "step_length_m", &HuboTaskConfig::step_length_m, [](double x) { return x >= 0.0 && x <= 0.3; },
              "is not in 0..0.3")
          .integer("steps_per_trial", &HuboTaskConfig::steps_per_trial, 1, 1000)
          .number("torso_height_m", &HuboTaskConfig::torso_height_m, positive, "is not > 0")
          .number("roll_bound_deg", &HuboTaskConfig::roll_bound_deg, positive, "is not > 0")
          .number("pitch_bound_deg", &HuboTaskConfig::pitch_bound_deg, positive, "is not > 0")
          .number("reward_failure", &HuboTaskConfig::reward_failure, any, "")
          .number("reward_fall", &HuboTaskConfig::reward_fall, any, "")
          .number("settle_s", &HuboTaskConfig::settle_s, non_negative, "is not >= 0")
          .integer("trajectory_every_ticks", &HuboTaskConfig::trajectory_every_ticks, 1, 1000)
          .integer("eval_episodes", &HuboTaskConfig::eval_episodes, 0, 100)
          .custom("sway_grid", &HuboTaskConfig::sway_grid, grid_setter("sway_grid", &HuboTaskConfig::sway_grid, "m"))
          .custom("velocity_grid", &HuboTaskConfig::velocity_grid,
                  grid_setter("velocity_grid", &HuboTaskConfig::velocity_grid, "m/s"));
  return fields;
}

}  // namespace

HuboTaskConfig hubo_task_config_from_json(const nlohmann::json& j, HuboTaskConfig base) {
  return hubo_fields().apply(j, base);
}

nlohmann::json to_json(const HuboTaskConfig& c) { return hubo_fields().to_json(c); }

}  // namespace gaitlab::host
