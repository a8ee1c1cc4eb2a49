// What a run directory keeps when training ends badly: a failing robot, a full disk, a kill, a
// second process, a stale emulator folder.
#include <catch2/catch.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "host/app/emulator_process.hpp"
#include "host/config/config_error.hpp"
#include "host/env/mega_balance.hpp"
#include "host/learn/dqn.hpp"
#include "host/run/run_context.hpp"
#include "host/run/run_dir.hpp"
#include "tests/integration/test_support.hpp"

using namespace gaitlab;
using namespace gaitlab::host;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) { return gaitlab::test::fresh_dir("gaitlab-test", name); }

// A level Mega that answers `commands_left` commands, then loses its link as an unplugged cable does.
class FailingMega : public Robot {
 public:
  explicit FailingMega(int64_t commands_left) : left_(commands_left) {
    caps_.robot = proto::RobotKind::Mega;
    caps_.joint_count = 6;
  }
  const proto::Capabilities& capabilities() const override { return caps_; }
  RobotSample command(const proto::JointCommand&) override {
    if (left_-- <= 0) throw LinkError("fake port: port gone (end of file)");
    RobotSample s;
    s.accel_g = {1.0, 0.0, 0.0};
    s.flags = proto::kSampleMoved;
    s.positions.assign(6, 0);
    return s;
  }
  void stop() noexcept override {}
  void resume() override {}
  std::string describe() const override { return "fake port"; }

 private:
  int64_t left_;
  proto::Capabilities caps_{};
};

nlohmann::json read(const fs::path& p) { return nlohmann::json::parse(std::ifstream(p)); }

MegaBalanceConfig short_episodes() {
  MegaBalanceConfig c;
  c.episode_steps = 10;
  return c;
}

DqnConfig small_dqn() {
  DqnConfig c;
  c.learning_starts = 20;  // updates happen before the failure, so the weights are not the initial ones
  c.batch_size = 8;
  c.checkpoint_every_episodes = 1000;  // the periodic checkpoint never comes: only the final save can
  return c;
}

}  // namespace

TEST_CASE("training that ends on a link error saves a checkpoint and a policy that match, then rethrows") {
  const fs::path root = fresh_dir("linkfail");
  RunDir run = RunDir::create(root, "r");
  RunContext ctx(run, Budget{}, nullptr);
  FailingMega robot(3 * 11 + 4);  // 3 episodes of a reset and 10 steps, then 4 commands into the 4th
  MegaBalanceTask task(robot, short_episodes());
  CHECK_THROWS_AS(train_dqn(task, small_dqn(), 1, ctx), LinkError);

  REQUIRE(fs::exists(run.checkpoint_path()));
  REQUIRE(fs::exists(run.policy_path()));
  const nlohmann::json checkpoint = *run.read_checkpoint();  // latest.json and its replay sidecar
  CHECK(checkpoint["loop"]["episodes"] == 3);
  CHECK(checkpoint["log_lines"] == 3);
  CHECK(run.read_log().size() == 3);

  // The policy is the checkpoint's: resumed with its budget already spent, the learner saves the
  // policy of exactly that state again.
  const nlohmann::json policy = read(run.policy_path());
  RunContext spent(run, Budget{checkpoint["loop"]["total_steps"].get<int64_t>(), 0, 0, 0}, nullptr);
  FailingMega healthy(1000);
  MegaBalanceTask again(healthy, short_episodes());
  train_dqn(again, small_dqn(), 1, spent, &checkpoint);
  CHECK(read(run.policy_path()) == policy);
  fs::remove_all(root);
}

TEST_CASE("an exception in a training loop is rethrown after the final save, and a failing save is named too") {
  int saves = 0;
  CHECK_THROWS_WITH(train_then_save([] { throw std::bad_alloc(); }, [&] { ++saves; }), Catch::Contains("bad_alloc"));
  CHECK(saves == 1);
  CHECK_THROWS_WITH(train_then_save([] { throw LinkError("port gone"); },
                                    [] { throw std::runtime_error("cannot write latest.json.tmp: No space"); }),
                    Catch::Contains("port gone") && Catch::Contains("No space"));
  train_then_save([] {}, [&] { ++saves; });
  CHECK(saves == 2);
}

TEST_CASE("a write error on log.jsonl stops training with a message naming the file and the error") {
  const fs::path root = fresh_dir("devfull");
  {
    RunDir made = RunDir::create(root, "r");
    made.write_config({{"seed", 1}});
  }
  fs::remove(root / "r" / "log.jsonl");
  fs::create_symlink("/dev/full", root / "r" / "log.jsonl");
  RunDir run = RunDir::open(root / "r");
  CHECK_THROWS_WITH(run.append_log({{"episode", 0}}),
                    Catch::Contains("log.jsonl") && Catch::Contains("No space left on device"));

  RunContext ctx(run, Budget{}, nullptr);
  FailingMega robot(1000);
  MegaBalanceTask task(robot, short_episodes());
  CHECK_THROWS_WITH(train_dqn(task, small_dqn(), 1, ctx), Catch::Contains("log.jsonl"));
  CHECK(run.log_lines() == 0);
  fs::remove_all(root);
}

TEST_CASE("a resume rolls log.jsonl back to the lines its checkpoint covers, torn line included") {
  const fs::path root = fresh_dir("rollback");
  {
    RunDir run = RunDir::create(root, "r");
    run.write_config({{"seed", 1}});
    RunContext ctx(run, Budget{}, nullptr);
    EpisodeStats s;
    for (s.episode = 0; s.episode < 3; ++s.episode) ctx.on_episode(s);
    ctx.save({{"loop", {{"episodes", 3}}}}, {{"learner", "dqn"}});
    for (; s.episode < 5; ++s.episode) ctx.on_episode(s);  // then a crash before the next checkpoint
    std::ofstream(run.log_path(), std::ios::app) << "{\"episode\": 5, \"ret";
  }
  RunDir run = RunDir::open(root / "r");
  CHECK(run.log_lines() == 5);
  const auto checkpoint = run.read_checkpoint();
  REQUIRE(checkpoint);
  CHECK((*checkpoint)["log_lines"] == 3);
  run.rollback_log((*checkpoint)["log_lines"].get<int64_t>());
  CHECK(run.log_lines() == 3);
  run.append_log({{"episode", 3}});
  const auto lines = run.read_log();
  REQUIRE(lines.size() == 4);
  for (size_t i = 0; i < lines.size(); ++i) CHECK(lines[i]["episode"] == i);
  fs::remove_all(root);
}

TEST_CASE("a run directory is locked while one process writes it, and the refusal names the holder") {
  const fs::path root = fresh_dir("lock");
  RunDir first = RunDir::create(root, "r");
  first.write_config({{"seed", 1}});
  CHECK_THROWS_AS(RunDir::open(root / "r"), ConfigError);
  CHECK_THROWS_WITH(RunDir::open(root / "r"), Catch::Contains("pid " + std::to_string(::getpid())));
  first.discard();
  CHECK_FALSE(fs::exists(root / "r"));
  fs::remove_all(root);
}

TEST_CASE("two runs created in the same second get directories of their own") {
  const fs::path root = fresh_dir("ids");
  RunDir a = RunDir::create(root, "walker__dqn__1__100");
  RunDir b = RunDir::create(root, "walker__dqn__1__100");
  CHECK(a.path().filename() == "walker__dqn__1__100");
  CHECK(b.path().filename() == "walker__dqn__1__100-2");
  std::ofstream(root / "plain-file") << "x";
  CHECK_THROWS_AS(RunDir::create(root / "plain-file", "r"), ConfigError);
  fs::remove_all(root);
}

TEST_CASE("opening a run removes the temporary files a kill -9 left behind") {
  const fs::path root = fresh_dir("stale-tmp");
  {
    RunDir run = RunDir::create(root, "r");
    run.write_config({{"seed", 1}});
    run.write_checkpoint_and_policy({{"a", 1}}, {{"learner", "dqn"}});
  }
  std::ofstream(root / "r" / "checkpoints" / "latest.json.tmp") << "{\"half";
  std::ofstream(root / "r" / "policy.json.tmp") << "{";
  RunDir run = RunDir::open(root / "r");
  CHECK_FALSE(fs::exists(root / "r" / "checkpoints" / "latest.json.tmp"));
  CHECK_FALSE(fs::exists(root / "r" / "policy.json.tmp"));
  CHECK((*run.read_checkpoint())["a"] == 1);
  fs::remove_all(root);
}

TEST_CASE("an unparsable checkpoint is a configuration error naming the file") {
  const fs::path root = fresh_dir("badckpt");
  {
    RunDir run = RunDir::create(root, "r");
    run.write_config({{"seed", 1}});
  }
  std::ofstream(root / "r" / "checkpoints" / "latest.json") << "{\"loop\": ";
  CHECK_THROWS_AS(read_run_checkpoint(root / "r"), ConfigError);
  CHECK_THROWS_WITH(read_run_checkpoint(root / "r"), Catch::Contains("latest.json"));
  fs::remove_all(root);
}

TEST_CASE("stale emulator folders of a dead hostd are removed, a live one's and unknown non-empty ones kept") {
  const fs::path tmp = fresh_dir("emu-dirs");
  const pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  REQUIRE(::waitpid(dead, nullptr, 0) == dead);
  const fs::path stale = tmp / ("gaitlab-emu-" + std::to_string(dead) + "-aaaaaa");
  const fs::path live = tmp / ("gaitlab-emu-" + std::to_string(::getpid()) + "-bbbbbb");
  const fs::path with_events = tmp / ("gaitlab-emu-" + std::to_string(dead) + "-cccccc");
  const fs::path old_empty = tmp / "gaitlab-emu-dddddd";  // named by a hostd before pids were in names
  const fs::path old_full = tmp / "gaitlab-emu-eeeeee";
  for (const auto& d : {stale, live, with_events, old_empty, old_full}) {
    fs::create_directories(d);
    fs::create_symlink("/dev/pts/nonexistent", d / "pty");
  }
  std::ofstream(with_events / "events.jsonl") << "{}\n";
  std::ofstream(old_full / "events.jsonl") << "{}\n";
  remove_stale_emulator_dirs(tmp);
  CHECK_FALSE(fs::exists(stale));
  CHECK_FALSE(fs::exists(with_events));
  CHECK_FALSE(fs::exists(old_empty));
  CHECK(fs::exists(live));
  CHECK(fs::exists(old_full));
  fs::remove_all(tmp);
}

TEST_CASE("bad values are quoted in messages as an excerpt, not whole") {
  const std::string huge(1 << 20, 'x');
  const std::string e = excerpt(huge);
  CHECK(e.size() < 120);
  CHECK_THAT(e, Catch::Contains("1048576 characters"));
  CHECK(excerpt("short") == "short");
}
