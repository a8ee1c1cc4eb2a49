// Task brat-walk on a scripted robot: action scaling within the joint limits, the reward's distance,
// energy, jerk and fall terms with an oracle, survival and the operator's distance without one.
#include <catch2/catch.hpp>

#include <cmath>
#include <deque>

#include "host/config/config_error.hpp"
#include "host/env/brat_walk.hpp"

using namespace gaitlab;
using namespace gaitlab::host;

namespace {

class ScriptedBrat : public Robot {
 public:
  ScriptedBrat() {
    caps_.robot = proto::RobotKind::Brat;
    caps_.joint_count = 6;
    for (int j = 0; j < 6; ++j) caps_.joints[j] = {proto::JointKind::ServoMicros, 900, 2100};
  }
  const proto::Capabilities& capabilities() const override { return caps_; }
  RobotSample command(const proto::JointCommand& cmd) override {
    commands.push_back(cmd);
    RobotSample s;
    s.accel_g = tilted ? std::array<double, 3>{0.9, 0.0, 0.3} : std::array<double, 3>{0.0, 0.0, 1.0};
    s.positions.assign(cmd.targets, cmd.targets + cmd.count);
    return s;
  }
  void stop() noexcept override {}
  void resume() override {}
  std::string describe() const override { return "scripted brat"; }

  proto::Capabilities caps_{};
  std::vector<proto::JointCommand> commands;
  bool tilted = false;
};

class ScriptedOracle : public WalkOracle {
 public:
  WalkTruth truth() override { return now; }
  void reset_world(uint64_t seed) override {
    ++resets;
    last_seed = seed;
    now = {};
  }
  WalkTruth now;
  int resets = 0;
  uint64_t last_seed = 0;
};

// The device rig's truth file: it cannot stand the robot up, its distance runs on across episodes.
class RigOracle : public WalkOracle {
 public:
  WalkTruth truth() override { return now; }
  void reset_world(uint64_t) override {}
  WalkTruth now;
};

class ScriptedOperator : public WalkOperator {
 public:
  void stand_up(int) override { ++stand_ups; }
  std::optional<double> distance_walked(int) override { return 0.25; }
  int stand_ups = 0;
};

}  // namespace

TEST_CASE("brat-walk maps actions into action_range of each joint's limits around its centre") {
  ScriptedBrat robot;
  BratWalkConfig c;
  c.action_range = 0.5;
  BratWalkTask task(robot, c, nullptr, nullptr);
  CHECK(task.spec().obs_dim == 3);
  CHECK(task.spec().action_dim == 6);
  CHECK(task.action_to_pulse(0, 0.0f) == 1500);
  CHECK(task.action_to_pulse(0, 1.0f) == 1800);   // centre + 0.5 * 600
  CHECK(task.action_to_pulse(0, -1.0f) == 1200);
  CHECK(task.action_to_pulse(0, 7.0f) == 1800);   // clipped to [-1, 1] first

  BratWalkConfig all;
  all.observe_joints = all.observe_action = all.observe_phase = true;
  CHECK(BratWalkTask(robot, all, nullptr, nullptr).spec().obs_dim == 3 + 6 + 6 + 2);

  ScriptedBrat mega;
  mega.caps_.robot = proto::RobotKind::Mega;
  CHECK_THROWS_WITH(BratWalkTask(mega, c, nullptr, nullptr), Catch::Contains("mega"));
  CHECK_THROWS_WITH(brat_walk_config_from_json({{"action_range", 1.5}}), Catch::Contains("task.action_range"));
  CHECK_THROWS_WITH(brat_walk_config_from_json({{"move_ms", 5}}), Catch::Contains("move_ms"));
}

TEST_CASE("brat-walk in simulation pays distance and charges energy, jerk and a fall") {
  ScriptedBrat robot;
  ScriptedOracle oracle;
  BratWalkConfig c;
  c.energy_cost = 0.1;
  c.jerk_cost = 0.01;
  c.fall_penalty = 2.0;
  BratWalkTask task(robot, c, &oracle, nullptr, 9);
  const auto obs = task.reset();
  CHECK(oracle.resets == 1);
  REQUIRE(robot.commands.size() == 1);
  CHECK(robot.commands[0].mode == proto::CommandMode::AbsoluteMicros);
  CHECK(robot.commands[0].targets[0] == 1500);  // the standing pose
  CHECK(obs[2] == Approx(1.0));

  oracle.now.distance = 0.05;
  const StepResult r = task.step({1, 0, 0, 0, 0, 0});  // joint 0: 1500 -> 1620 us
  const double moved = 120 * (3.14159265358979 / 2) / 1000;
  CHECK(r.reward == Approx(0.05 - 0.1 * moved - 0.01 * moved));
  CHECK_FALSE(r.terminated);
  CHECK(robot.commands.back().duration_ms == c.move_ms);

  oracle.now.distance = 0.08;
  oracle.now.fallen = true;
  const StepResult f = task.step({1, 0, 0, 0, 0, 0});  // no travel: no energy, jerk = |0 - moved|
  CHECK(f.fell);
  CHECK(f.terminated);
  CHECK(f.reward == Approx(0.03 - 0.01 * moved - 2.0));
  CHECK(task.episode_distance() == Approx(0.08));
  CHECK_THROWS_AS(task.step({0, 0, 0, 0, 0, 0}), std::logic_error);

  // An oracle that does not reset (the device rig's truth file) still gives per-episode distances.
  RigOracle file;
  file.now = {0.5, false};
  BratWalkTask rig(robot, c, &file, nullptr, 9);
  rig.reset();
  file.now.distance = 0.6;
  rig.step({0, 0, 0, 0, 0, 0});
  CHECK(rig.episode_distance() == Approx(0.1));

  task.reset();
  CHECK(oracle.last_seed != 0);
}

TEST_CASE("brat-walk on the robot pays survival within the tilt limit and adds the operator's distance") {
  ScriptedBrat robot;
  ScriptedOperator op;
  BratWalkConfig c;
  c.episode_steps = 2;
  c.energy_cost = c.jerk_cost = 0.0;
  BratWalkTask task(robot, c, nullptr, &op);
  task.reset();
  CHECK(op.stand_ups == 1);
  CHECK(task.step({0, 0, 0, 0, 0, 0}).reward == Approx(c.survival_reward));
  const StepResult last = task.step({0, 0, 0, 0, 0, 0});
  CHECK(last.truncated);
  CHECK(last.reward == Approx(c.survival_reward + 0.25));
  CHECK(task.episode_distance() == Approx(0.25));

  task.reset();
  robot.tilted = true;  // about 72 degrees from up
  const StepResult fell = task.step({0, 0, 0, 0, 0, 0});
  CHECK(fell.fell);
  CHECK(fell.terminated);
  CHECK(fell.reward == Approx(-c.fall_penalty + 0.25));
}
