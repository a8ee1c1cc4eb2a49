#pragma once
// The settings of the HUBO tasks (hubo_task.hpp), apart from the simulation, so that hostd's
// config reading builds without the emulator too.
#include <vector>

#include <nlohmann/json.hpp>

namespace gaitlab::host {

struct HuboTaskConfig {
  double step_length_m = 0.0;  // L: 0 (hubo-step, the seed's Table 5), 0.15 or 0.20 (Tables 6, 7)
  int steps_per_trial = 20;
  double torso_height_m = 0.74;  // the walking posture: torso origin above the ground
  double roll_bound_deg = 5.0;   // Theta_l = -Theta_u: the coronal failure bound on the torso's roll
  double pitch_bound_deg =
      2.0;  // the sagittal failure bound on the torso's pitch: the seed's "2 degrees (failure condition)"
  double reward_failure = -1.0;       // R, the coronal punishment
  double reward_fall = -10.0;         // the sagittal "high negative value"
  double settle_s = 1.0;              // lowering into the posture before the first step
  int trajectory_every_ticks = 10;    // trajectory files: a row every this many 1 ms ticks
  int eval_episodes = 1;              // hostd train: greedy trials at the end, each to a trajectory file
  std::vector<double> sway_grid;      // the coronal action grid, m; empty: 0, 0.005, ..., 0.100
  std::vector<double> velocity_grid;  // the sagittal action grid, m/s; empty: 0, 0.05, ..., 0.60
};

// Reads {"step_length_m": .., ...} over `base`; throws ConfigError naming "task.<key>" and the value.
HuboTaskConfig hubo_task_config_from_json(const nlohmann::json& j, HuboTaskConfig base);
nlohmann::json to_json(const HuboTaskConfig& c);

}  // namespace gaitlab::host
