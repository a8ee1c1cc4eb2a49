#include <catch2/catch.hpp>
#include <cmath>
#include <deque>

#include "host/env/mega_balance.hpp"
#include "host/config/config_error.hpp"

using namespace gaitlab;
using namespace gaitlab::host;

namespace {

// A Mega that answers each command with the next scripted sample and records the commands.
class ScriptedMega : public Robot {
 public:
  ScriptedMega() {
    caps_.robot = proto::RobotKind::Mega;
    caps_.joint_count = 6;
  }
  const proto::Capabilities& capabilities() const override { return caps_; }
  RobotSample command(const proto::JointCommand& cmd) override {
    commands.push_back(cmd);
    REQUIRE_FALSE(script.empty());
    RobotSample s = script.front();
    script.pop_front();
    return s;
  }
  void stop() noexcept override {}
  void resume() override {}
  std::string describe() const override { return "scripted mega"; }

  std::deque<RobotSample> script;
  std::vector<proto::JointCommand> commands;
  proto::Capabilities caps_{};
};

RobotSample tilted(double deg, bool moved = true) {
  RobotSample s;
  const double r = deg * M_PI / 180.0;
  s.accel_g = {std::cos(r), std::sin(r), 0.0};
  s.flags = moved ? proto::kSampleMoved : 0;
  s.positions.assign(6, 0);
  return s;
}

}  // namespace

TEST_CASE("the observation is the accelerometer and its negation, in g") {
  ScriptedMega robot;
  RobotSample s;
  s.accel_g = {1.02, -0.07, 0.11};
  robot.script.push_back(s);
  robot.script.push_back(s);
  MegaBalanceConfig homing;
  homing.reset_pose = true;
  MegaBalanceTask task(robot, homing);
  const auto obs = task.reset();
  REQUIRE(obs.size() == 6);
  CHECK(obs[0] == Approx(1.02f));
  CHECK(obs[1] == Approx(-0.07f));
  CHECK(obs[2] == Approx(0.11f));
  CHECK(obs[3] == Approx(-1.02f));
  CHECK(obs[4] == Approx(0.07f));
  CHECK(obs[5] == Approx(-0.11f));
  // reset drives the joints home with one absolute command
  REQUIRE(robot.commands.size() == 1);
  CHECK(robot.commands[0].mode == proto::CommandMode::AbsoluteSteps);
  CHECK(robot.commands[0].count == 6);

  // By default the robot carries on from where the last episode left it: reset only reads.
  MegaBalanceTask carry_on(robot, {});
  carry_on.reset();
  REQUIRE(robot.commands.size() == 2);
  CHECK(robot.commands[1].mode == proto::CommandMode::RelativeSteps);
  for (int j = 0; j < 6; ++j) CHECK(robot.commands[1].targets[j] == 0);
}

TEST_CASE("with observe_joints the state adds each joint's position, scaled by its limits to -1..1") {
  ScriptedMega robot;
  for (int j = 0; j < 6; ++j) robot.caps_.joints[j] = {proto::JointKind::StepperSteps, -200, 400};
  RobotSample s = tilted(0);
  s.positions = {-200, 400, 100, 250, 0, -50};
  robot.script = {s};
  MegaBalanceConfig cfg;
  cfg.observe_joints = true;
  MegaBalanceTask task(robot, cfg);
  REQUIRE(task.spec().obs_dim == 12);
  const auto obs = task.reset();
  REQUIRE(obs.size() == 12);
  CHECK(obs[0] == Approx(1.0f));
  const float expected[6] = {-1.0f, 1.0f, 0.0f, 0.5f, -1.0f / 3.0f, -0.5f};
  for (int j = 0; j < 6; ++j) CHECK(obs[6 + j] == Approx(expected[j]));
  CHECK(MegaBalanceTask(robot, {}).spec().obs_dim == 6);  // the seed's state: the accelerometer alone
}

TEST_CASE("with observe_action the state adds the last action, one-hot, cleared by a reset") {
  ScriptedMega robot;
  robot.script = {tilted(0), tilted(1), tilted(2), tilted(0)};
  MegaBalanceConfig cfg;
  cfg.observe_action = true;
  MegaBalanceTask task(robot, cfg);
  REQUIRE(task.spec().obs_dim == 18);
  auto one_hot = [](const std::vector<float>& obs) {
    std::vector<float> tail(obs.begin() + 6, obs.end());
    return tail;
  };
  std::vector<float> expected(12, 0.0f);
  CHECK(one_hot(task.reset()) == expected);
  expected[7] = 1.0f;
  CHECK(one_hot(task.step(7).obs) == expected);
  expected[7] = 0.0f;
  expected[2] = 1.0f;
  CHECK(one_hot(task.step(2).obs) == expected);
  CHECK(one_hot(task.reset()) == std::vector<float>(12, 0.0f));
  cfg.observe_joints = true;
  CHECK(MegaBalanceTask(robot, cfg).spec().obs_dim == 24);  // accelerometer, joints, then the action
}

TEST_CASE("the pushes preset's task sees the joints and the last action and gets up after 20 falls") {
  const MegaBalanceConfig pushes = mega_balance_preset("pushes");
  CHECK(pushes.observe_joints);
  CHECK(pushes.observe_action);
  CHECK(pushes.get_up_after_falls == 20);
  const MegaBalanceConfig seed = mega_balance_preset("seed002");
  CHECK_FALSE(seed.observe_joints);
  CHECK_FALSE(seed.observe_action);
  CHECK(seed.get_up_after_falls == 0);
}

TEST_CASE("each of the twelve actions turns exactly one stepper ten steps one way") {
  for (int a = 0; a < 12; ++a) {
    ScriptedMega robot;
    robot.script = {tilted(0), tilted(1)};
    MegaBalanceTask task(robot, {});
    task.reset();
    task.step(a);
    const auto& cmd = robot.commands.back();
    CHECK(cmd.mode == proto::CommandMode::RelativeSteps);
    int moved = 0;
    for (int j = 0; j < 6; ++j) {
      if (cmd.targets[j] != 0) {
        ++moved;
        CHECK(j == a % 6);
        CHECK(cmd.targets[j] == (a < 6 ? 10 : -10));
      }
    }
    CHECK(moved == 1);
  }
}

TEST_CASE("a tilt beyond the threshold earns the maximum negative reward and counts as a fall") {
  ScriptedMega robot;
  MegaBalanceConfig cfg;
  cfg.tilt_threshold_deg = 12;
  robot.script = {tilted(0), tilted(13), tilted(11), tilted(11, false)};
  MegaBalanceTask task(robot, cfg);
  task.reset();
  const auto fall = task.step(0);
  CHECK(fall.fell);
  CHECK(fall.reward == cfg.reward_fall);
  CHECK_FALSE(fall.terminated);  // the suspended robot carries on
  const auto ok = task.step(1);
  CHECK_FALSE(ok.fell);
  CHECK(ok.reward == cfg.reward_in_range);
  const auto still = task.step(2);
  CHECK(still.reward == cfg.reward_still);
}

TEST_CASE("after get_up_after_falls falls in a row the robot drives every joint home, and the state is read there") {
  ScriptedMega robot;
  MegaBalanceConfig cfg;
  cfg.get_up_after_falls = 2;
  RobotSample home = tilted(1);
  home.accel_g = {0.99, 0.0, 0.02};
  // reset; fall, in range, fall, fall -> home; fall
  robot.script = {tilted(0), tilted(13), tilted(2), tilted(13), tilted(14), home, tilted(13)};
  MegaBalanceTask task(robot, cfg);
  task.reset();
  CHECK(task.step(0).fell);
  CHECK_FALSE(task.step(1).fell);  // in range: the count starts again
  CHECK(task.step(2).fell);
  REQUIRE(robot.commands.size() == 4);
  const auto second = task.step(3);
  CHECK(second.fell);
  CHECK(second.reward == cfg.reward_fall);  // the fall is still paid for
  REQUIRE(robot.commands.size() == 6);
  CHECK(robot.commands[5].mode == proto::CommandMode::AbsoluteSteps);
  for (int j = 0; j < 6; ++j) CHECK(robot.commands[5].targets[j] == 0);
  CHECK(second.obs[2] == Approx(0.02f));  // the state after getting up
  CHECK(task.step(4).fell);  // one fall after getting up: no second homing yet
  CHECK(robot.commands.size() == 7);
}

TEST_CASE("undoing the last move earns reward_undo, another joint or the same way does not") {
  ScriptedMega robot;
  MegaBalanceConfig cfg;
  cfg.reward_undo = -0.07;
  robot.script = {tilted(0), tilted(1), tilted(2), tilted(3), tilted(4), tilted(5)};
  MegaBalanceTask task(robot, cfg);
  task.reset();
  CHECK(task.step(0).reward == cfg.reward_in_range);  // L hip +10: the first move undoes nothing
  CHECK(task.step(6).reward == cfg.reward_undo);      // L hip -10: straight back
  CHECK(task.step(6).reward == cfg.reward_in_range);  // L hip -10 again: onward
  CHECK(task.step(3).reward == cfg.reward_in_range);  // R hip +10: another joint
  CHECK(task.step(9).reward == cfg.reward_undo);      // R hip -10
  // A new episode forgets the last move: nothing to undo.
  robot.script.push_back(tilted(5));
  robot.script.push_back(tilted(6));
  task.reset();
  CHECK(task.step(3).reward == cfg.reward_in_range);
}

TEST_CASE("every action's command takes action_ms, so a move a limit refuses still takes its time") {
  ScriptedMega robot;
  MegaBalanceConfig cfg;
  cfg.action_ms = 85;
  robot.script = {tilted(0), tilted(1)};
  MegaBalanceTask task(robot, cfg);
  task.reset();
  task.step(4);
  CHECK(robot.commands.back().duration_ms == 85);
  CHECK(MegaBalanceConfig{}.action_ms >= 62);  // the firmware's 10-step move fits in the default
}

TEST_CASE("an episode is truncated after episode_steps, or terminated on a fall when asked") {
  ScriptedMega robot;
  MegaBalanceConfig cfg;
  cfg.episode_steps = 2;
  robot.script = {tilted(0), tilted(1), tilted(2)};
  MegaBalanceTask task(robot, cfg);
  task.reset();
  CHECK_FALSE(task.step(0).truncated);
  CHECK(task.step(0).truncated);

  ScriptedMega robot2;
  cfg.terminate_on_fall = true;
  robot2.script = {tilted(0), tilted(40)};
  MegaBalanceTask task2(robot2, cfg);
  task2.reset();
  const auto r = task2.step(3);
  CHECK(r.terminated);
  CHECK_FALSE(r.truncated);
}

TEST_CASE("a task config names the bad key and its value") {
  try {
    mega_balance_config_from_json({{"tilt_threshold_deg", 120}});
    FAIL("accepted a 120 degree threshold");
  } catch (const ConfigError& e) {
    CHECK_THAT(e.what(), Catch::Contains("task.tilt_threshold_deg") && Catch::Contains("120"));
  }
  try {
    mega_balance_config_from_json({{"tilt_treshold", 5}});
    FAIL("accepted a misspelt key");
  } catch (const ConfigError& e) {
    CHECK_THAT(e.what(), Catch::Contains("task.tilt_treshold") && Catch::Contains("unknown"));
  }
  const auto c = mega_balance_config_from_json(to_json(MegaBalanceConfig{}));
  CHECK(c.tilt_threshold_deg == MegaBalanceConfig{}.tilt_threshold_deg);
}

TEST_CASE("the task refuses a robot that is not the Mega biped") {
  ScriptedMega robot;
  robot.caps_.robot = proto::RobotKind::Brat;
  CHECK_THROWS_WITH(MegaBalanceTask(robot, {}), Catch::Contains("brat"));
}
