// hostd against gaitlab-emu over real pseudo-terminals: the path a user takes with a real board.
#include <catch2/catch.hpp>
#include <fcntl.h>
#include <pty.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "tests/integration/child_process.hpp"
#include "tests/integration/hostd_support.hpp"
#include "tests/integration/test_support.hpp"

using namespace gaitlab::test;
namespace fs = std::filesystem;

namespace {

size_t count_of(const std::string& text, const std::string& needle) {
  size_t n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("every program answers --help") {
  for (const auto& args : std::vector<std::vector<std::string>>{{bin("hostd"), "--help"},
                                                                 {bin("hostd"), "train", "--help"},
                                                                 {bin("hostd"), "eval", "--help"},
                                                                 {bin("hostd"), "probe", "--help"},
                                                                 {bin("hostd"), "bench", "--help"},
                                                                 {bin("gaitlab-emu"), "--help"}}) {
    ChildProcess p(args);
    REQUIRE(p.wait_exit(10s) == 0);
    CHECK_THAT(p.out(), Catch::Contains("--"));
  }
}

TEST_CASE("hostd probe prints the emulated Mega's capabilities and a sample") {
  const fs::path dir = fresh_dir("gaitlab-it", "probe");
  Emulator emu(dir);
  ChildProcess probe({bin("hostd"), "probe", "--port", emu.pty.string(), "--json"});
  REQUIRE(probe.wait_exit(10s) == 0);
  const auto j = nlohmann::json::parse(probe.out());
  CHECK(j["capabilities"]["robot"] == "mega");
  CHECK(j["capabilities"]["joint_count"] == 6);
  CHECK(j["capabilities"]["heartbeat_timeout_ms"] == 250);
  // Standing level, the sensor's +X axis points up (seed 002, Table I).
  CHECK(j["sample"]["accel_g"][0].get<double>() == Approx(1.0).margin(0.1));
  fs::remove_all(dir);
}

TEST_CASE("hostd probe fails with exit code 1 when nothing answers") {
  int master = -1, slave = -1;
  char name[128];
  REQUIRE(::openpty(&master, &slave, name, nullptr, nullptr) == 0);
  const auto start = std::chrono::steady_clock::now();
  ChildProcess probe({bin("hostd"), "probe", "--port", name});
  REQUIRE(probe.wait_exit(10s) == 1);
  CHECK(std::chrono::steady_clock::now() - start < 6s);
  CHECK_THAT(probe.err(), Catch::Contains(name));
  ::close(master);
  ::close(slave);

  ChildProcess missing({bin("hostd"), "probe", "--port", "/dev/ttyNOPE9"});
  REQUIRE(missing.wait_exit(10s) == 1);
  CHECK_THAT(missing.err(), Catch::Contains("/dev/ttyNOPE9"));
}

TEST_CASE("a short training run over the emulator's pty writes a complete run directory") {
  const fs::path root = fresh_dir("gaitlab-it", "train");
  ChildProcess train({bin("hostd"), "train", "--robot", "mega", "--learner", "dqn", "--steps", "400",
                      "--seed", "2", "--run-dir", root.string()});
  REQUIRE(train.wait_exit(120s) == 0);
  INFO(train.err());
  const auto dir = run_dir_in(root);
  REQUIRE(dir);
  CHECK_THAT(dir->filename().string(), Catch::StartsWith("mega-balance__dqn__2__"));
  CHECK(fs::exists(*dir / "config.json"));
  CHECK(fs::exists(*dir / "policy.json"));
  CHECK(fs::exists(*dir / "checkpoints" / "latest.json"));
  CHECK(fs::exists(*dir / "curve.png"));
  const auto log = read_jsonl(*dir / "log.jsonl");
  REQUIRE(log.size() >= 2);
  for (const char* key : {"episode", "charts/episodic_return", "charts/episodic_length", "charts/SPS", "reward_window",
                          "wall_s", "losses/td_loss"}) {
    CHECK(log.back().contains(key));
  }
  CHECK(log.back()["total_steps"].get<int>() >= 400);
  CHECK_THAT(train.out(), Catch::Contains("reward_window_last"));
  const auto policy = nlohmann::json::parse(std::ifstream(*dir / "policy.json"));
  CHECK(policy["learner"] == "dqn");

  ChildProcess eval({bin("hostd"), "eval", "--policy", (*dir / "policy.json").string(), "--episodes", "1"});
  REQUIRE(eval.wait_exit(60s) == 0);
  const auto result = nlohmann::json::parse(eval.out());
  CHECK(result["episodes"] == 1);
  CHECK(result["steps"].get<int>() > 0);
  fs::remove_all(root);
}

TEST_CASE("killing hostd mid-run makes the emulator stop the motors within 300 ms") {
  const fs::path dir = fresh_dir("gaitlab-it", "kill");
  Emulator emu(dir);
  ChildProcess train({bin("hostd"), "train", "--port", emu.pty.string(), "--steps", "10000000", "--quiet",
                      "--run-dir", (dir / "runs").string()});
  REQUIRE(emu.process.wait_stdout_contains("\"session\"", 10s));
  REQUIRE(wait_log_lines(dir / "runs", 1, 60s));
  const size_t timeouts_before = count_of(emu.process.out(), "\"link_timeout\"");
  const auto killed = std::chrono::steady_clock::now();
  train.signal(SIGKILL);
  REQUIRE(emu.process.wait_stdout(
      [&](const std::string& s) { return count_of(s, "\"link_timeout\"") > timeouts_before; }, 2s));
  const auto elapsed = std::chrono::steady_clock::now() - killed;
  CHECK(std::chrono::duration_cast<std::chrono::milliseconds>(elapsed).count() <= 300);
  const std::string out = emu.process.out();
  const std::string last_timeout = out.substr(out.rfind("\"link_timeout\""));
  CHECK_THAT(last_timeout.substr(0, last_timeout.find('\n')), Catch::Contains("\"motors\":\"off\""));
  fs::remove_all(dir);
}

TEST_CASE("garbage written into the pty is counted and the session survives") {
  const fs::path dir = fresh_dir("gaitlab-it", "garbage");
  Emulator emu(dir);
  ChildProcess train({bin("hostd"), "train", "--port", emu.pty.string(), "--steps", "1500", "--quiet",
                      "--run-dir", (dir / "runs").string()});
  REQUIRE(emu.process.wait_stdout_contains("\"session\"", 10s));
  // A second writer on the same line, as a noisy cable would be. Each burst ends in a delimiter and
  // is one write(), so the tty keeps it whole between hostd's own frames.
  const int fd = ::open(emu.pty.c_str(), O_WRONLY | O_NOCTTY);
  REQUIRE(fd >= 0);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(1, 255);
  const int bursts = 10;
  for (int k = 1; k <= bursts; ++k) {
    std::vector<uint8_t> junk(40);
    for (auto& b : junk) b = static_cast<uint8_t>(byte(rng));
    junk.push_back(0);
    REQUIRE(::write(fd, junk.data(), junk.size()) == static_cast<ssize_t>(junk.size()));
    REQUIRE(emu.process.wait_stdout_contains("\"count\":" + std::to_string(k), 5s));
  }
  ::close(fd);
  REQUIRE(train.wait_exit(120s) == 0);
  CHECK_THAT(emu.process.out(), Catch::Contains("\"bad_frame\""));
  fs::remove_all(dir);
}

TEST_CASE("Ctrl-C stops the motors, checkpoints, exits 0, and --resume continues the run") {
  const fs::path root = fresh_dir("gaitlab-it", "sigint");
  ChildProcess train({bin("hostd"), "train", "--steps", "10000000", "--quiet", "--run-dir", root.string()});
  REQUIRE(wait_log_lines(root, 1, 60s));
  train.signal(SIGINT);
  REQUIRE(train.wait_exit(20s) == 0);
  CHECK_THAT(train.out(), Catch::Contains("stopped: interrupted"));
  const auto dir = run_dir_in(root);
  REQUIRE(dir);
  REQUIRE(fs::exists(*dir / "checkpoints" / "latest.json"));
  CHECK_THAT(read_jsonl(*dir / "emulator.jsonl").back().dump(), Catch::Contains("exit"));
  bool estopped = false;
  for (const auto& e : read_jsonl(*dir / "emulator.jsonl")) estopped = estopped || e["event"] == "estop";
  CHECK(estopped);

  const auto before = read_jsonl(*dir / "log.jsonl");
  REQUIRE_FALSE(before.empty());
  const int64_t steps_before = before.back()["total_steps"].get<int64_t>();
  ChildProcess resume({bin("hostd"), "train", "--resume", dir->string(), "--steps",
                       std::to_string(steps_before + 400), "--quiet"});
  REQUIRE(resume.wait_exit(120s) == 0);
  INFO(resume.err());
  const auto after = read_jsonl(*dir / "log.jsonl");
  REQUIRE(after.size() > before.size());
  CHECK(after.back()["episode"].get<int64_t>() > before.back()["episode"].get<int64_t>());
  // An episode the budget cuts short is not logged; the checkpoint holds every step taken.
  const auto checkpoint = nlohmann::json::parse(std::ifstream(*dir / "checkpoints" / "latest.json"));
  CHECK(checkpoint["loop"]["total_steps"].get<int64_t>() >= steps_before + 400);
  fs::remove_all(root);
}

TEST_CASE("bad command lines and configs exit 2 and name the key and the value") {
  const fs::path dir = fresh_dir("gaitlab-it", "badcfg");
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> mentions;
  };
  std::ofstream(dir / "malformed.json") << "{\"dqn\": {\"temperature\": ";
  std::ofstream(dir / "badvalue.json") << R"({"dqn": {"temperature": -3}})";
  std::ofstream(dir / "badkey.json") << R"({"task": {"tilt_treshold": 5}})";
  const std::vector<Case> cases = {
      {{bin("hostd"), "train", "--robot", "hexapod"}, {"--robot", "hexapod"}},
      {{bin("hostd"), "train", "--robot", "brat"}, {"dqn", "brat-walk", "neat"}},
      {{bin("hostd"), "train", "--robot", "mega", "--task", "brat-walk"}, {"brat-walk", "--robot brat"}},
      {{bin("hostd"), "train", "--learner", "ppo"}, {"--learner", "ppo"}},
      {{bin("hostd"), "train", "--config", (dir / "malformed.json").string()}, {"malformed.json", "JSON"}},
      {{bin("hostd"), "train", "--config", (dir / "badvalue.json").string()}, {"dqn.temperature", "-3"}},
      {{bin("hostd"), "train", "--config", (dir / "badkey.json").string()}, {"task.tilt_treshold", "5"}},
      {{bin("hostd"), "train", "--preset", "fancy"}, {"fancy"}},
      {{bin("hostd"), "train", "--steps", "many"}, {"--steps", "many"}},
      {{bin("hostd"), "eval"}, {"--policy", "--baseline"}},
      {{bin("hostd"), "eval", "--baseline", "walk"}, {"walk", "gait-hips"}},
      {{bin("hostd"), "train", "--pushes", "--port", "/dev/ttyUSB0"}, {"--pushes", "--port /dev/ttyUSB0"}},
      {{bin("gaitlab-emu"), "--robot", "hexapod", "--pty", (dir / "p").string()}, {"hexapod"}},
  };
  for (const auto& c : cases) {
    ChildProcess p(c.args);
    const auto code = p.wait_exit(20s);
    INFO(c.args[1] << " " << (c.args.size() > 2 ? c.args[2] : "") << " -> " << p.err());
    CHECK(code == 2);
    for (const auto& m : c.mentions) CHECK_THAT(p.err() + p.out(), Catch::Contains(m));
  }
  CHECK_FALSE(fs::exists(fs::path("runs") / "never"));
  fs::remove_all(dir);
}

TEST_CASE("budgets, ports, config sizes and resume targets that cannot work exit 2 naming the flag or key and the value") {
  const fs::path dir = fresh_dir("gaitlab-it", "badinput");
  const fs::path runs = dir / "runs";
  std::ofstream(dir / "overflow.json") << R"({"dqn": {"learning_rate": 1e400}})";
  std::ofstream(dir / "wide.json") << R"({"dqn": {"hidden": [100000000]}})";
  std::ofstream(dir / "buffer.json") << R"({"dqn": {"buffer_size": 2000000000}})";
  std::ofstream(dir / "afile") << "x";
  fs::create_directories(dir / "empty");
  fs::create_directories(dir / "torn" / "checkpoints");
  std::ofstream(dir / "torn" / "config.json") << R"({"learner": "dqn", "task_name": "mega-balance", "run": {"seed": 1}})";
  std::ofstream(dir / "torn" / "checkpoints" / "latest.json") << R"({"loop": )";
  const std::string train = bin("hostd");
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> mentions;
  };
  const std::vector<Case> cases = {
      {{train, "train", "--steps", "-1"}, {"--steps", "-1"}},
      {{train, "train", "--episodes", "-3"}, {"--episodes", "-3"}},
      {{train, "train", "--minutes", "-1"}, {"--minutes", "-1"}},
      {{train, "train", "--minutes", "nan"}, {"--minutes", "nan"}},
      {{train, "train", "--minutes", "inf"}, {"--minutes", "inf"}},
      {{train, "train", "--steps", "73786976294838206464"}, {"--steps", "73786976294838206464"}},
      {{train, "bench", "walker-steps", "--seconds", "nan"}, {"--seconds", "nan"}},
      {{train, "train", "--baud", "0"}, {"--baud", "0"}},
      {{train, "train", "--port", "tcp://nohost"}, {"--port", "tcp://nohost"}},
      {{train, "train", "--port", "tcp://:5760"}, {"tcp://:5760", "no host"}},
      {{train, "train", "--port", "tcp://h:99999"}, {"tcp://h:99999", "99999"}},
      {{train, "probe", "--port", "tcp://h:x"}, {"tcp://h:x"}},
      {{train, "train", "--config", dir.string()}, {dir.string(), "is a directory"}},
      {{train, "train", "--config", (dir / "overflow.json").string()}, {"overflow.json", "1e400"}},
      {{train, "train", "--config", (dir / "wide.json").string()}, {"dqn.hidden", "100000000"}},
      {{train, "train", "--config", (dir / "buffer.json").string()}, {"dqn.buffer_size", "2000000000"}},
      {{train, "train", "--resume", (dir / "missing").string()}, {"--resume", "missing"}},
      {{train, "train", "--resume", (dir / "empty").string()}, {"--resume", "empty"}},
      {{train, "train", "--resume", (dir / "torn").string()}, {"latest.json", "not valid JSON"}},
      {{train, "train", "--run-dir", (dir / "afile").string()}, {"--run-dir", "afile"}},
      {{bin("gaitlab-emu"), "--bogus"}, {"--bogus"}},
      {{bin("gaitlab-emu"), "--robot", "mega", "--pty", (dir / "p").string(), "--heartbeat-timeout-ms", "1"},
       {"--heartbeat-timeout-ms"}},
  };
  for (const auto& c : cases) {
    std::vector<std::string> args = c.args;
    if (args[1] == "train") args.insert(args.end(), {"--run-dir", runs.string()});
    if (c.args.size() > 3 && c.args[2] == "--run-dir") args = c.args;
    ChildProcess p(args);
    const auto code = p.wait_exit(20s);
    INFO(c.args[1] << " " << (c.args.size() > 2 ? c.args[2] : "") << " -> " << p.err());
    CHECK(code == 2);
    for (const auto& m : c.mentions) CHECK_THAT(p.err() + p.out(), Catch::Contains(m));
  }
  CHECK(fs::is_empty(dir / "empty"));
  CHECK_FALSE(run_dir_in(runs));  // nothing refused left a run directory behind

  // A 4 MB value in a config comes back as an excerpt of it, not whole.
  std::ofstream(dir / "huge.json") << R"({"dqn": {"temperature": ")" << std::string(4 << 20, 'x') << R"("}})";
  ChildProcess huge({train, "train", "--config", (dir / "huge.json").string(), "--run-dir", runs.string()});
  REQUIRE(huge.wait_exit(20s) == 2);
  CHECK_THAT(huge.err(), Catch::Contains("dqn.temperature"));
  CHECK(huge.err().size() < 500);
  fs::remove_all(dir);
}

namespace {

// `hostd eval --baseline NAME` for one episode of world `seed`; its JSON.
nlohmann::json eval_baseline(const std::string& baseline, const std::string& seed, const std::vector<std::string>& extra) {
  std::vector<std::string> args = {bin("hostd"), "eval", "--baseline", baseline, "--episodes", "1", "--seed", seed};
  args.insert(args.end(), extra.begin(), extra.end());
  ChildProcess p(args);
  const auto code = p.wait_exit(60s);
  INFO(p.err());
  REQUIRE(code == 0);
  return nlohmann::json::parse(p.out());
}

}  // namespace

TEST_CASE("hostd eval --baseline scores a blind gait alike over the pty and in-process, and --pushes changes its world") {
  auto eval = [](const std::vector<std::string>& extra) { return eval_baseline("gait-hips", "3", extra); };
  const nlohmann::json pty = eval({});
  const nlohmann::json in_process = eval({"--in-process"});
  CHECK(pty.at("baseline") == "gait-hips");
  CHECK(pty.at("steps") == 200);
  CHECK(pty.at("mean_reward").get<double>() == in_process.at("mean_reward").get<double>());
  const nlohmann::json pushed = eval({"--pushes"});
  CHECK(pushed.at("mean_reward").get<double>() == eval({"--pushes", "--in-process"}).at("mean_reward").get<double>());
  // The pushes tip the blind gait past the tilt threshold: it falls where it stood before.
  CHECK(pty.at("falls") == 0);
  CHECK(pushed.at("falls").get<int>() > 0);
}

TEST_CASE("under pushes the lean baseline keeps the body level where a blind gait does not, by the emulator's ground truth") {
  auto eval = [](const std::string& baseline, const std::vector<std::string>& extra) {
    return eval_baseline(baseline, "101", extra);
  };
  const nlohmann::json lean = eval("lean", {"--in-process", "--pushes"});
  const nlohmann::json blind = eval("gait-hips", {"--in-process", "--pushes"});
  INFO(lean.dump() << "\n" << blind.dump());
  const auto over = [](const nlohmann::json& j) { return j.at("truth").at("tilt_over_threshold_steps").get<int>(); };
  CHECK(over(lean) * 5 < over(blind));
  CHECK(lean.at("truth").at("mean_tilt_deg").get<double>() < blind.at("truth").at("mean_tilt_deg").get<double>());
  CHECK(lean.at("mean_reward").get<double>() > blind.at("mean_reward").get<double>());
  // Over the pty there is no ground truth to report.
  CHECK_FALSE(eval("lean", {}).contains("truth"));
}

TEST_CASE("a run with the pushes preset keeps its task keys, and hostd eval replays its policy on that task") {
  const fs::path root = fresh_dir("gaitlab-it", "pushes");
  ChildProcess train({bin("hostd"), "train", "--robot", "mega", "--learner", "dqn", "--in-process", "--pushes",
                      "--preset", "pushes", "--steps", "400", "--quiet", "--run-dir", root.string()});
  REQUIRE(train.wait_exit(120s) == 0);
  INFO(train.err());
  const auto dir = run_dir_in(root);
  REQUIRE(dir);
  const auto config = nlohmann::json::parse(std::ifstream(*dir / "config.json"));
  CHECK(config.at("preset") == "pushes");
  CHECK(config.at("task").at("observe_action") == true);
  CHECK(config.at("task").at("observe_joints") == true);
  CHECK(config.at("task").at("get_up_after_falls") == 20);
  CHECK(config.at("dqn").at("n_step") == 5);
  // The accelerometer and its negation, six joints, twelve one-hot actions.
  CHECK(nlohmann::json::parse(std::ifstream(*dir / "policy.json")).at("obs_dim") == 24);
  ChildProcess eval({bin("hostd"), "eval", "--policy", (*dir / "policy.json").string(), "--in-process", "--pushes",
                     "--episodes", "1"});
  REQUIRE(eval.wait_exit(60s) == 0);
  INFO(eval.err());
  CHECK(nlohmann::json::parse(eval.out()).at("steps") == 200);
}

TEST_CASE("every learner trains on the walker in-process, leaves a policy and a checkpoint, and hostd eval replays it") {
  const fs::path root = fresh_dir("gaitlab-it", "walker");
  const std::vector<std::vector<std::string>> runs = {
      {"--learner", "neat", "--generations", "2", "--threads", "2"},
      {"--learner", "ars", "--generations", "2", "--threads", "2"},
      {"--learner", "ddpg", "--steps", "1200"},
      {"--learner", "dqn", "--steps", "1700"},  // the grid's flailing can stand up to the 1600-step limit
  };
  for (const auto& extra : runs) {
    const fs::path dir = root / extra[1];
    std::vector<std::string> args = {bin("hostd"), "train", "--task", "walker", "--quiet", "--run-dir", dir.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    ChildProcess train(args);
    const auto code = train.wait_exit(120s);
    INFO(extra[1] << ": " << train.err());
    REQUIRE(code == 0);
    const auto run = run_dir_in(dir);
    REQUIRE(run);
    CHECK_THAT(run->filename().string(), Catch::StartsWith("walker__" + extra[1] + "__1__"));
    CHECK(fs::exists(*run / "policy.json"));
    CHECK(fs::exists(*run / "checkpoints" / "latest.json"));
    const auto log = read_jsonl(*run / "log.jsonl");
    const bool population = extra[1] == "neat" || extra[1] == "ars";
    if (population) CHECK(log.size() == 2);  // one line per generation / iteration
    REQUIRE_FALSE(log.empty());
    CHECK(log.back().contains("charts/episodic_return"));
    CHECK(log.back()["charts/SPS"].get<double>() > 0.0);  // every learner's speed, under CleanRL's name
    CHECK(log.back()["rollouts"].get<int>() == (extra[1] == "neat" ? 150 : extra[1] == "ars" ? 33 : 1));
    const auto policy = nlohmann::json::parse(std::ifstream(*run / "policy.json"));
    CHECK(policy["learner"] == extra[1]);
    if (extra[1] == "dqn") CHECK(policy["actions"] == 81);  // the 3-level grid over 4 motors

    // The task comes from the run's config.json; episodes run on held-out terrains.
    ChildProcess eval({bin("hostd"), "eval", "--policy", (*run / "policy.json").string(), "--episodes", "3",
                       "--threads", "2"});
    REQUIRE(eval.wait_exit(60s) == 0);
    const auto result = nlohmann::json::parse(eval.out());
    CHECK(result["task"] == "walker");
    CHECK(result["learner"] == extra[1]);
    CHECK(result["episodes"] == 3);
    CHECK(result["steps"].get<int>() >= 3);
    CHECK(result["min_return"].get<double>() <= result["mean_return"].get<double>());
  }

  // A walker policy does not fit the Mega's task, and the message says by how much.
  const auto ars_run = run_dir_in(root / "ars");
  REQUIRE(ars_run);
  ChildProcess wrong({bin("hostd"), "eval", "--policy", (*ars_run / "policy.json").string(), "--task", "mega-balance",
                      "--in-process"});
  REQUIRE(wrong.wait_exit(60s) == 2);
  CHECK_THAT(wrong.err(), Catch::Contains("24 inputs"));

  ChildProcess with_port({bin("hostd"), "train", "--task", "walker", "--learner", "ars", "--port", "/dev/ttyUSB0"});
  REQUIRE(with_port.wait_exit(20s) == 2);
  CHECK_THAT(with_port.err(), Catch::Contains("--port /dev/ttyUSB0"));
  fs::remove_all(root);
}

TEST_CASE("hostd compare trains learners x seeds and writes compare.md, compare.json and compare.png") {
  const fs::path root = fresh_dir("gaitlab-it", "compare");
  ChildProcess compare({bin("hostd"), "compare", "--task", "walker", "--learners", "ars,ddpg", "--seeds", "2",
                        "--budget-steps", "1500", "--eval-episodes", "2", "--threads", "2", "--run-dir",
                        root.string()});
  const auto code = compare.wait_exit(300s);
  INFO(compare.err());
  REQUIRE(code == 0);
  const auto compare_dir = run_dir_in(root);
  REQUIRE(compare_dir);
  CHECK_THAT(compare_dir->filename().string(), Catch::StartsWith("walker__compare__2__"));
  const auto summary = nlohmann::json::parse(std::ifstream(*compare_dir / "compare.json"));
  REQUIRE(summary["runs"].size() == 4);
  for (const auto& r : summary["runs"]) {
    CHECK(r["eval"]["episodes"] == 2);
    CHECK(r["steps"].get<int>() > 0);
    const fs::path run = *compare_dir / (r["learner"].get<std::string>() + "-seed" + std::to_string(r["seed"].get<int>()));
    CHECK(fs::exists(run / "policy.json"));
    CHECK(fs::exists(run / "log.jsonl"));
  }
  std::ifstream md_file(*compare_dir / "compare.md");
  const std::string md((std::istreambuf_iterator<char>(md_file)), std::istreambuf_iterator<char>());
  CHECK_THAT(md, Catch::Contains("| ars |") && Catch::Contains("| ddpg |") && Catch::Contains("falls / 100 episodes"));
  // The blind and scripted policies on the same held-out episodes, beside the learners.
  REQUIRE(summary["baselines"].size() == 4);
  for (const auto& b : summary["baselines"]) CHECK(b["eval"]["episodes"] == 2);
  CHECK(summary["baselines"][0]["baseline"] == "zero");
  CHECK(summary["baselines"][0]["eval"]["falls"] == 2);
  CHECK_THAT(md, Catch::Contains("| heuristic |") && Catch::Contains("| zero |"));
  CHECK_THAT(compare.out(), Catch::Contains("compare.md"));
  CHECK(fs::exists(*compare_dir / "compare.png"));

  ChildProcess bad({bin("hostd"), "compare", "--learners", "ars,ppo", "--run-dir", root.string()});
  REQUIRE(bad.wait_exit(20s) == 2);
  CHECK_THAT(bad.err(), Catch::Contains("ppo"));
  ChildProcess hubo_learner({bin("hostd"), "compare", "--learners", "cmac-q", "--run-dir", root.string()});
  REQUIRE(hubo_learner.wait_exit(20s) == 2);
  CHECK_THAT(hubo_learner.err(), Catch::Contains("cmac-q learns the HUBO tasks"));
  fs::remove_all(root);
}

TEST_CASE("hostd eval --baseline plays a walker baseline in-process and prints its summary") {
  ChildProcess eval({bin("hostd"), "eval", "--task", "walker", "--baseline", "zero", "--episodes", "3", "--threads", "2"});
  REQUIRE(eval.wait_exit(60s) == 0);
  const auto e = nlohmann::json::parse(eval.out());
  CHECK(e["baseline"] == "zero");
  CHECK(e["task"] == "walker");
  CHECK(e["episodes"] == 3);
  CHECK(e["falls"] == 3);
  CHECK(e["mean_return"].get<double>() < -80.0);
  ChildProcess bad({bin("hostd"), "eval", "--task", "walker", "--baseline", "gait-hips"});
  REQUIRE(bad.wait_exit(20s) == 2);
  CHECK_THAT(bad.err(), Catch::Contains("gait-hips") && Catch::Contains("heuristic"));
}

TEST_CASE("hostd bench ars-walker reports its best evaluation when the time runs out") {
  ChildProcess bench({bin("hostd"), "bench", "ars-walker", "--minutes", "0.02", "--threads", "2", "--quiet"});
  REQUIRE(bench.wait_exit(120s) == 0);
  const auto b = nlohmann::json::parse(bench.out());
  CHECK(b["bench"] == "ars-walker");
  CHECK(b["reached"] == false);  // 1.2 s is far too short to walk
  CHECK(b["eval_episodes"] == 20);
  CHECK(b["episodes"].get<int>() > 0);
  CHECK(b["iterations"].get<int>() >= 1);
  CHECK(b["eval_return"].get<double>() < 300.0);
  CHECK(b["eval_return"].get<double>() > -200.0);  // the final policy was evaluated: a real return
  CHECK(b["wall_s"].get<double>() >= 1.2);
  CHECK(b["config"]["reward_clip"] == 1.0);
}

TEST_CASE("hostd bench neat-xor and walker-steps print one JSON object each") {
  ChildProcess xor_bench({bin("hostd"), "bench", "neat-xor", "--seeds", "3"});
  REQUIRE(xor_bench.wait_exit(60s) == 0);
  const auto x = nlohmann::json::parse(xor_bench.out());
  CHECK(x["bench"] == "neat-xor");
  CHECK(x["solved"] == 3);
  for (const char* key : {"generations_median", "generations_worst", "evaluations_median", "evaluations_per_s", "wall_s"}) {
    CHECK(x.contains(key));
  }
  ChildProcess walker_bench({bin("hostd"), "bench", "walker-steps", "--seconds", "0.5"});
  REQUIRE(walker_bench.wait_exit(60s) == 0);
  const auto w = nlohmann::json::parse(walker_bench.out());
  CHECK(w["bench"] == "walker-steps");
  CHECK(w["steps_per_s_single"].get<double>() > 0);
  CHECK(w["steps_per_s_all"].get<double>() > 0);
  CHECK(w["lockstep_envs"] == 16);
  CHECK(w["lockstep_steps_per_s_single"].get<double>() > 0);
  CHECK(w["lockstep_steps_per_s_all"].get<double>() > 0);
  CHECK(w["lockstep_ratio_to_gymnasium"].size() == 2);

  // Side by side with tools/bench-gymnasium-walker's output (written here by hand: no Gymnasium).
  const fs::path root = fresh_dir("gaitlab-it", "peer");
  std::ofstream(root / "peer.json") << R"({"bench": "gymnasium-walker-steps", "steps_per_s": 5000.0})";
  ChildProcess with_peer({bin("hostd"), "bench", "walker-steps", "--seconds", "0.5", "--peer", (root / "peer.json").string()});
  REQUIRE(with_peer.wait_exit(60s) == 0);
  const auto p = nlohmann::json::parse(with_peer.out());
  CHECK(p["peer"]["steps_per_s"] == 5000.0);
  CHECK(p["ratio_to_peer"].get<double>() == Approx(p["steps_per_s_single"].get<double>() / 5000.0));
  CHECK(p["lockstep_ratio_to_peer"].get<double>() == Approx(p["lockstep_steps_per_s_single"].get<double>() / 5000.0));
  std::ofstream(root / "bad.json") << R"({"steps_per_s": "fast"})";
  ChildProcess bad({bin("hostd"), "bench", "walker-steps", "--peer", (root / "bad.json").string()});
  REQUIRE(bad.wait_exit(20s) == 2);
  CHECK_THAT(bad.err(), Catch::Contains("steps_per_s") && Catch::Contains("\"fast\""));
  fs::remove_all(root);
}

TEST_CASE("hostd bench humanoid-steps runs HUBO's description and names a bad one") {
  ChildProcess bench({bin("hostd"), "bench", "humanoid-steps", "--seconds", "0.3"});
  REQUIRE(bench.wait_exit(60s) == 0);
  const auto j = nlohmann::json::parse(bench.out());
  CHECK(j["bench"] == "humanoid-steps");
  CHECK(j["robot"] == "hubo");
  CHECK(j["fell"] == false);
  CHECK(j["simulated_s_per_wall_s"].get<double>() > 0);
  CHECK(j["simulated_s"].get<double>() == Approx(j["ticks_per_s"].get<double>() * j["wall_s"].get<double>() * 0.001));
  const fs::path root = fresh_dir("gaitlab-it", "urdf");
  std::ofstream(root / "bad.urdf") << R"(<robot name="bad"><link name="base"/></robot>)";
  ChildProcess bad({bin("hostd"), "bench", "humanoid-steps", "--urdf", (root / "bad.urdf").string()});
  REQUIRE(bad.wait_exit(20s) == 2);
  CHECK_THAT(bad.err(), Catch::Contains("bad.urdf") && Catch::Contains("root link must be named torso, not base"));
  fs::remove_all(root);
}

TEST_CASE("hostd bench hubo-trials prints its JSON for a tiny budget, on both tasks, and refuses a task it does not have") {
  ChildProcess bench({bin("hostd"), "bench", "hubo-trials", "--seeds", "1", "--max-trials", "2", "--quiet"});
  REQUIRE(bench.wait_exit(120s) == 0);
  const auto j = nlohmann::json::parse(bench.out());
  CHECK(j["bench"] == "hubo-trials");
  CHECK(j["task"] == "hubo-step");
  // Two trials are not enough to converge; an unconverged seed counts as the budget.
  CHECK(j["converged"] == 0);
  CHECK(j["trials_to_converge"] == nlohmann::json::array({2}));
  CHECK(j["trials_median"] == 2.0);
  CHECK(j["converged_sway"].size() == 1);
  ChildProcess forward({bin("hostd"), "bench", "hubo-trials", "--task", "hubo-forward", "--step-length", "0.2", "--seeds", "1",
                        "--max-trials", "1", "--quiet"});
  REQUIRE(forward.wait_exit(120s) == 0);
  const auto f = nlohmann::json::parse(forward.out());
  CHECK(f["task"] == "hubo-forward");
  CHECK(f["step_length_m"] == 0.2);
  for (const char* key : {"converged_final_velocity", "max_abs_pitch_deg_after", "placement_error_m", "greedy_steps"}) {
    CHECK(f[key].size() == 1);
  }
  ChildProcess walker({bin("hostd"), "bench", "hubo-trials", "--task", "walker"});
  REQUIRE(walker.wait_exit(20s) == 2);
  CHECK_THAT(walker.err(), Catch::Contains("--task walker is not hubo-step or hubo-forward"));
}

TEST_CASE("neat trains brat-walk on the emulated BRAT and a second run starts from its population") {
  const fs::path root = fresh_dir("gaitlab-it", "brat");
  std::ofstream(root / "small.json") << R"({"neat": {"population_size": 6}, "task": {"episode_steps": 5}})";
  ChildProcess sim({bin("hostd"), "train", "--robot", "brat", "--learner", "neat", "--generations", "2", "--config",
                    (root / "small.json").string(), "--quiet", "--run-dir", (root / "sim").string()});
  REQUIRE(sim.wait_exit(120s) == 0);
  const auto sim_run = run_dir_in(root / "sim");
  REQUIRE(sim_run);
  CHECK_THAT(sim_run->filename().string(), Catch::StartsWith("brat-walk__neat__1__"));
  const auto log = read_jsonl(*sim_run / "log.jsonl");
  REQUIRE(log.size() == 2);
  CHECK(log[0]["rollouts"] == 6);
  const auto policy = nlohmann::json::parse(std::ifstream(*sim_run / "policy.json"));
  CHECK(policy["learner"] == "neat");

  // --init-from carries the population on; the generation budget counts from where it stopped.
  ChildProcess next({bin("hostd"), "train", "--robot", "brat", "--learner", "neat", "--generations", "1", "--init-from",
                     sim_run->string(), "--config", (root / "small.json").string(), "--quiet", "--run-dir",
                     (root / "next").string()});
  REQUIRE(next.wait_exit(120s) == 0);
  const auto next_run = run_dir_in(root / "next");
  REQUIRE(next_run);
  const auto next_log = read_jsonl(*next_run / "log.jsonl");
  REQUIRE(next_log.size() == 1);
  CHECK(next_log[0]["generation"] == 3);

  ChildProcess wrong({bin("hostd"), "train", "--robot", "brat", "--learner", "ars", "--init-from", sim_run->string(),
                      "--run-dir", (root / "wrong").string()});
  REQUIRE(wrong.wait_exit(20s) == 2);
  CHECK_THAT(wrong.err(), Catch::Contains("--init-from"));
  fs::remove_all(root);
}

TEST_CASE("cmac-q trains hubo-step in a run directory, resumes it, and hubo-forward starts from its coronal agent") {
  const fs::path root = fresh_dir("gaitlab-it", "hubo");
  std::ofstream(root / "short.json") << R"({"task": {"steps_per_trial": 2, "settle_s": 0.3, "trajectory_every_ticks": 50}})";
  auto train = [&](std::vector<std::string> extra) {
    std::vector<std::string> argv = {bin("hostd"), "train", "--task", "hubo-step", "--learner", "cmac-q", "--quiet",
                                     "--run-dir", (root / "runs").string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return argv;
  };
  ChildProcess first(train({"--episodes", "3", "--config", (root / "short.json").string()}));
  REQUIRE(first.wait_exit(120s) == 0);
  const fs::path run = fs::path(output_value(first.out(), "run"));
  CHECK(output_value(first.out(), "stopped") == "episodes");
  CHECK(read_jsonl(run / "log.jsonl").size() == 3);
  // trials.csv has a row per trial; the evaluation episode's trajectory names its columns.
  std::ifstream trials(run / "trials.csv");
  std::string line;
  int rows = 0;
  while (std::getline(trials, line)) ++rows;
  CHECK(rows == 4);
  std::ifstream trajectory(run / "trajectories" / "eval-1.csv");
  REQUIRE(trajectory);
  std::getline(trajectory, line);
  CHECK(line == "# gaitlab humanoid trajectory v1");
  while (std::getline(trajectory, line) && line.rfind('#', 0) == 0) {
  }
  for (const char* column : {"t,step,torso_x", "q_l_hip_yaw", "ft_r_tz", "zmp_x", "com_y", "roll_deg", "ref_r_sole_z"}) {
    CHECK_THAT(line, Catch::Contains(column));
  }
  for (const char* png : {"parameter.png", "posture.png", "com.png", "feet.png"}) CHECK(fs::file_size(run / "figures" / png) > 0);

  ChildProcess resumed({bin("hostd"), "train", "--resume", run.string(), "--episodes", "5", "--quiet"});
  REQUIRE(resumed.wait_exit(120s) == 0);
  const auto log = read_jsonl(run / "log.jsonl");
  REQUIRE(log.size() == 5);
  CHECK(log.back()["episode"] == 4);
  ChildProcess eval({bin("hostd"), "eval", "--policy", (run / "policy.json").string(), "--episodes", "1"});
  REQUIRE(eval.wait_exit(120s) == 0);
  const auto evaluated = nlohmann::json::parse(eval.out());
  CHECK(evaluated["task"] == "hubo-step");
  CHECK(evaluated["steps"].size() == 1);

  ChildProcess forward({bin("hostd"), "train", "--task", "hubo-forward", "--learner", "cmac-q", "--init-from", run.string(),
                        "--episodes", "1", "--config", (root / "short.json").string(), "--quiet", "--run-dir",
                        (root / "runs").string()});
  REQUIRE(forward.wait_exit(120s) == 0);
  const nlohmann::json config = nlohmann::json::parse(std::ifstream(fs::path(output_value(forward.out(), "run")) / "config.json"));
  CHECK(config["task"]["step_length_m"] == 0.15);
  CHECK(config["cmac-q"]["gamma"] == 0.7);  // the seed's Table 6

  // A grid of one sway that falls and one that walks: the run stops on its own, converged.
  std::ofstream(root / "converges.json")
      << R"({"task": {"steps_per_trial": 2, "settle_s": 0.3, "sway_grid": [0.1, 0.06], "eval_episodes": 0}})";
  ChildProcess converges(train({"--config", (root / "converges.json").string()}));
  REQUIRE(converges.wait_exit(120s) == 0);
  CHECK(output_value(converges.out(), "stopped") == "converged");
  CHECK_THAT(output_value(converges.out(), "converged"), Catch::StartsWith("at trial "));
  CHECK_THAT(converges.err(), Catch::Contains("no evaluation episode (task.eval_episodes 0)"));

  std::ofstream(root / "bad.json") << R"({"task": {"step_length_m": 0.5}})";
  ChildProcess bad(train({"--config", (root / "bad.json").string()}));
  REQUIRE(bad.wait_exit(20s) == 2);
  CHECK_THAT(bad.err(), Catch::Contains("task.step_length_m") && Catch::Contains("0.5"));
  ChildProcess wrong({bin("hostd"), "train", "--task", "walker", "--learner", "cmac-q", "--quiet"});
  REQUIRE(wrong.wait_exit(20s) == 2);
  CHECK_THAT(wrong.err(), Catch::Contains("cmac-q trains the HUBO tasks"));
  fs::remove_all(root);
}

TEST_CASE("Ctrl-C in a cmac-q run leaves its checkpoint and policy, and --resume continues it") {
  const fs::path root = fresh_dir("gaitlab-it", "hubo-sigint");
  // Sways too small to walk: the run never converges, so only the Ctrl-C can stop it early.
  std::ofstream(root / "short.json") << R"({"task": {"steps_per_trial": 2, "settle_s": 0.3, "sway_grid": [0, 0.005]}})";
  ChildProcess train({bin("hostd"), "train", "--task", "hubo-step", "--learner", "cmac-q", "--episodes", "1000", "--config",
                      (root / "short.json").string(), "--quiet", "--run-dir", (root / "runs").string()});
  REQUIRE(wait_log_lines(root / "runs", 2, 60s));
  train.signal(SIGINT);
  REQUIRE(train.wait_exit(30s) == 0);
  CHECK_THAT(train.out(), Catch::Contains("stopped: interrupted"));
  CHECK_THAT(train.err(), Catch::Contains("no figures: interrupted before the evaluation episodes"));
  const auto dir = run_dir_in(root / "runs");
  REQUIRE(dir);
  const auto checkpoint = nlohmann::json::parse(std::ifstream(*dir / "checkpoints" / "latest.json"));
  const auto log = read_jsonl(*dir / "log.jsonl");
  CHECK(checkpoint["loop"]["episodes"] == log.size());
  CHECK(nlohmann::json::parse(std::ifstream(*dir / "policy.json"))["learner"] == "cmac-q");
  ChildProcess resumed({bin("hostd"), "train", "--resume", dir->string(), "--episodes", std::to_string(log.size() + 1),
                        "--quiet"});
  REQUIRE(resumed.wait_exit(60s) == 0);
  CHECK(read_jsonl(*dir / "log.jsonl").size() == log.size() + 1);
  fs::remove_all(root);
}
