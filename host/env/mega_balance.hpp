#pragma once
// Task `mega-balance`: seed 002's learning problem on the Mega biped. The state is the accelerometer
// reading and its negation (x, y, z, -x, -y, -z) in g (and, with observe_joints and observe_action,
// the joints and the last action); the 12 actions turn one of the six steppers 10 steps one way or
// the other; the reward punishes a tilt beyond a threshold (the suspended robot cannot really fall,
// so a large tilt stands for a fall), pays a little for staying in range, and charges a little for
// standing still, so that leaning on the suspension does not pay, and for undoing the last move (the
// same joint straight back), which is standing still in two steps.
//
// Every action takes at least action_ms of the world's time, as the real robot's loop does: a move
// a joint limit refuses used to answer at once, and with pushes a DQN learned to stop the emulated
// world's clock by commanding such moves over and over.
//
// Whether a policy needs the accelerometer here is measured, not assumed: `hostd eval --baseline`
// runs blind and scripted policies (host/learn/baselines.hpp) on the same worlds as a learned one,
// with or without the emulator's pushes (hostd --pushes), and README "Figures" tabulates them.

#include <nlohmann/json.hpp>
#include <string>

#include "host/env/env.hpp"
#include "host/link/robot.hpp"

namespace gaitlab::host {

struct MegaBalanceConfig {
  int step_size = 10;                 // steps per action (seed 002: 10)
  // Every action's command takes this long (JOINT_COMMAND duration_ms; the board answers when both
  // the move and the time are done): a 10-step move at the firmware's rate takes 62 ms, and a move a
  // joint limit refuses takes as long, so standing still does not stop the world's clock.
  int action_ms = 70;
  // Tilt beyond this counts as a fall. The seed gives no number. 6: the pushes the hips can hold
  // (sim/mega/README.md) tip a body that does not lean against them past it, up to about 9 degrees;
  // at 12 only pushes the hips cannot hold did, and a blind policy fell as often as one that leans.
  double tilt_threshold_deg = 6.0;
  double reward_fall = -1.0;          // "maximum negative reward"
  double reward_in_range = 0.1;       // "small positive reward" for keeping the tilt in range
  double reward_still = -0.05;        // "small negative reward" when the robot did not move
  double reward_undo = -0.05;         // in range, but the move undid the last one
  double still_accel_g = 0.002;       // an accel change below this (and no joint moved) is standing still
  int up_axis = 0;                    // accelerometer axis that points up when level (seed Table I: x)
  int episode_steps = 200;            // steps per episode (the seed's "epoch")
  bool terminate_on_fall = false;     // the seed's robot hangs and carries on after a "fall"
  // After this many falls in a row the robot gets up: every joint drives home (0 = never). A knee
  // or an ankle at its limit can press a foot on its disc and hold the body past the threshold,
  // and a policy that has not learnt the long way back would stay there for the rest of the run.
  int get_up_after_falls = 0;
  // Adds the six joints' positions (the board's step counts, scaled by each joint's limits from the
  // capabilities to -1..1) to the state. Off: the seed's state is the accelerometer alone, and a
  // policy that cannot see a joint at its limit keeps pushing it there.
  bool observe_joints = false;
  // Adds the last action, one-hot over the 12 (all zero after a reset or a get-up). The undo cost
  // depends on it: without it the same state earns +0.1 or -0.05 depending on a move the policy
  // cannot see, and the reward is not a function of the state and the action.
  bool observe_action = false;
  // reset() drives every joint back to the power-on pose (0). Off by default: the seed's robot
  // hangs and carries on from epoch to epoch, so drifting into a tilt is what it must learn to avoid
  // (with a reset every 200 steps, random actions alone rarely reach the threshold).
  bool reset_pose = false;
};

// The task settings a preset starts from: the defaults (seed 002's state), except for the preset
// "pushes", which adds the joints and the last action to the state and gets up after 20 falls in a
// row, so that a policy can see where its legs are and what it just did, and a knee pinned at its
// limit does not end the run (README "Figures").
MegaBalanceConfig mega_balance_preset(const std::string& preset);

// Throws ConfigError naming the key and the value for an unknown key or an out-of-range value.
MegaBalanceConfig mega_balance_config_from_json(const nlohmann::json& j, MegaBalanceConfig base = {});
nlohmann::json to_json(const MegaBalanceConfig& c);

class MegaBalanceTask : public Env {
 public:
  MegaBalanceTask(Robot& robot, const MegaBalanceConfig& config);
  const EnvSpec& spec() const override { return spec_; }
  std::vector<float> reset() override;
  using Env::step;
  StepResult step(int action) override;

  // Maps an action to (joint, signed steps): actions 0..5 turn joints 0..5 forward, 6..11 backward.
  static std::pair<int, int> action_to_joint(int action, int step_size);

 private:
  std::vector<float> observe(const RobotSample& s) const;

  Robot& robot_;
  MegaBalanceConfig config_;
  EnvSpec spec_;
  RobotSample last_;
  int last_action_ = -1;
  int steps_ = 0;
  int falls_in_a_row_ = 0;
};

}  // namespace gaitlab::host
