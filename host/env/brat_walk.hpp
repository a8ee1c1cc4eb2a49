#pragma once
// Task `brat-walk` (seed 004): the BRAT learns a gait. Observations are the three accelerations in g
// (the seed's inputs), optionally the six joint positions, the previous action and a gait clock
// (sin, cos), each scaled to about [-1, 1]. An action is six joint angles, each component in
// [-1, 1] spanning action_range of the joint's limits (from CAPABILITIES) around their centre,
// reached over move_ms: the full +-54 degrees of every joint at once mostly throws the robot over,
// which teaches a learner nothing but to stand still. The episode starts from the standing pose.
//
// Reward, in simulation (an oracle knows the ground truth, docs/brat.md):
//   per step  Δdistance (m, forward)  -  energy_cost · Σ|Δθ| (rad)  -  jerk_cost · Σ|Δθ - Δθ_prev| (rad)
//   a fall (the oracle's `fallen`, or the board's own tilt fault) ends the episode with -fall_penalty.
// So an episode's return is the distance walked without falling, minus energy and jerk.
// On the real robot (no oracle): survival_reward per step while the tilt stays within
// tilt_fall_deg, -fall_penalty and the end of the episode beyond it, and, with an operator, the
// distance they measured (m) added at the end of each episode.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/env/env.hpp"
#include "host/link/robot.hpp"

namespace gaitlab::host {

struct BratWalkConfig {
  int move_ms = 200;             // each action's move time (the SSC-32's T)
  int episode_steps = 60;        // 60 moves of 200 ms: 12 s
  bool observe_joints = false;   // append the six joint positions
  bool observe_action = false;   // append the previous action
  bool observe_phase = false;    // append sin and cos of a gait clock (period gait_period_ms)
  int gait_period_ms = 1200;     // observe_phase: one gait cycle
  double action_range = 0.2;     // fraction of each joint's half-range an action may use around its centre
  double energy_cost = 0.002;    // per radian of joint travel
  double jerk_cost = 0.002;      // per radian of change in joint velocity between moves
  double fall_penalty = 1.0;     // fitness units (m)
  double survival_reward = 0.01; // real robot: per step within the tilt limit
  double tilt_fall_deg = 45.0;   // real robot: tilt beyond this is a fall
  int settle_ms = 600;           // reset: the move back to the standing pose
};

// Throws ConfigError naming the key and the value.
BratWalkConfig brat_walk_config_from_json(const nlohmann::json& j, BratWalkConfig base = {});
nlohmann::json to_json(const BratWalkConfig& c);

struct WalkTruth {
  double distance = 0.0;  // m forward since the last reset_world
  bool fallen = false;
};

// What only a simulation knows or can do: the ground truth, and standing the robot back up.
class WalkOracle {
 public:
  virtual ~WalkOracle() = default;
  virtual WalkTruth truth() = 0;
  virtual void reset_world(uint64_t seed) = 0;
};

// The human beside a real robot: stands it up between episodes and may report the distance walked.
class WalkOperator {
 public:
  virtual ~WalkOperator() = default;
  virtual void stand_up(int episode) = 0;
  virtual std::optional<double> distance_walked(int episode) = 0;  // m, or none when not measured
};

class BratWalkTask : public Env {
 public:
  // oracle: simulation (may be null on the real robot); op: the operator (may be null).
  // Throws std::invalid_argument when the robot is not a BRAT (six servo joints).
  BratWalkTask(Robot& robot, const BratWalkConfig& config, WalkOracle* oracle, WalkOperator* op,
               uint64_t seed = 1);
  const EnvSpec& spec() const override { return spec_; }
  std::vector<float> reset() override;
  using Env::step;
  StepResult step(const std::vector<float>& action) override;

  // The logical pulse (us) an action component asks of joint j: -1 = min, +1 = max.
  int16_t action_to_pulse(int joint, float a) const;
  int episodes_started() const { return episode_; }
  double episode_distance() const { return distance_; }

 private:
  std::vector<float> observe(const RobotSample& s) const;

  Robot& robot_;
  BratWalkConfig config_;
  WalkOracle* oracle_;
  WalkOperator* operator_;
  uint64_t seed_;
  EnvSpec spec_;
  std::vector<proto::JointSpec> joints_;
  std::vector<float> prev_action_;
  std::vector<double> prev_delta_rad_;
  std::vector<int16_t> pulses_;
  double last_distance_ = 0.0;
  double start_distance_ = 0.0;
  double distance_ = 0.0;
  int steps_ = 0;
  int episode_ = 0;
  bool running_ = false;
};

}  // namespace gaitlab::host
