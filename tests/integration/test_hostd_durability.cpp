// hostd's run directories when a run ends badly or is resumed: the link dies, Ctrl-C while
// connecting, a start that fails, a crash after the last checkpoint, a second process, a crash right
// after a rename, a checkpoint from before the replay sidecar.
#include <catch2/catch.hpp>
#include <pty.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "host/learn/blob.hpp"
#include "tests/integration/hostd_support.hpp"

using namespace gaitlab::test;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

nlohmann::json read_json(const fs::path& p) { return nlohmann::json::parse(std::ifstream(p)); }

}  // namespace

TEST_CASE("training whose link dies exits 1 with the message and leaves a checkpoint and the policy of it") {
  const fs::path dir = fresh_dir("gaitlab-it", "linkdies");
  std::ofstream(dir / "short.json") << R"({"task": {"episode_steps": 20}, "dqn": {"checkpoint_every_episodes": 1000}})";
  std::optional<Emulator> emu(std::in_place, dir);
  ChildProcess train({bin("hostd"), "train", "--port", emu->pty.string(), "--steps", "10000000", "--config",
                      (dir / "short.json").string(), "--quiet", "--run-dir", (dir / "runs").string()});
  REQUIRE(wait_log_lines(dir / "runs", 3, 60s));
  emu->process.signal(SIGKILL);  // the board vanishes, as an unplugged cable does
  REQUIRE(train.wait_exit(30s) == 1);
  CHECK_THAT(train.err(), Catch::Contains(emu->pty.string()) || Catch::Contains("port"));
  const auto run = run_dir_in(dir / "runs");
  REQUIRE(run);
  const auto log = read_jsonl(*run / "log.jsonl");
  const nlohmann::json checkpoint = read_json(*run / "checkpoints" / "latest.json");
  // The periodic checkpoint never came: this one is the final save, covering every logged episode.
  CHECK(checkpoint["log_lines"] == log.size());
  CHECK(checkpoint["loop"]["episodes"] == log.size());
  const std::string policy = slurp(*run / "policy.json");
  REQUIRE_FALSE(policy.empty());

  // The policy is the checkpoint's: a resume whose budget is already spent saves that state's
  // policy again, byte for byte.
  const std::string spent = std::to_string(checkpoint["loop"]["total_steps"].get<int64_t>());
  ChildProcess resume({bin("hostd"), "train", "--resume", run->string(), "--steps", spent, "--quiet"});
  REQUIRE(resume.wait_exit(60s) == 0);
  CHECK(slurp(*run / "policy.json") == policy);
  fs::remove_all(dir);
}

TEST_CASE("Ctrl-C while hostd connects to a silent board exits 130 at once and leaves no run directory") {
  const fs::path root = fresh_dir("gaitlab-it", "connect-sigint");
  int master = -1, slave = -1;
  char name[128];
  REQUIRE(::openpty(&master, &slave, name, nullptr, nullptr) == 0);
  ChildProcess train({bin("hostd"), "train", "--port", name, "--quiet", "--run-dir", root.string()});
  // The run directory is made after the stop handler is installed and before connecting.
  REQUIRE(eventually([&] { return run_dir_in(root).has_value(); }, 10s));
  const auto signalled = std::chrono::steady_clock::now();
  train.signal(SIGINT);
  REQUIRE(train.wait_exit(10s) == 130);
  const auto took = std::chrono::steady_clock::now() - signalled;
  CHECK(std::chrono::duration_cast<std::chrono::milliseconds>(took).count() < 1000);  // not the 3.5 s handshake
  CHECK_THAT(train.err(), Catch::Contains("interrupted while connecting"));
  CHECK_FALSE(run_dir_in(root));
  ::close(master);
  ::close(slave);
  fs::remove_all(root);
}

TEST_CASE("a start that fails leaves no run directory") {
  const fs::path root = fresh_dir("gaitlab-it", "failed-start");
  ChildProcess missing({bin("hostd"), "train", "--port", "/dev/ttyNOPE9", "--quiet", "--run-dir", root.string()});
  REQUIRE(missing.wait_exit(20s) == 1);
  CHECK_THAT(missing.err(), Catch::Contains("/dev/ttyNOPE9"));
  ChildProcess baud({bin("hostd"), "train", "--port", "/dev/ttyNOPE9", "--baud", "0", "--run-dir", root.string()});
  REQUIRE(baud.wait_exit(20s) == 2);
  CHECK_FALSE(run_dir_in(root));
  fs::remove_all(root);
}

TEST_CASE("train --resume rolls log.jsonl back to its checkpoint, appends emulator.jsonl, refuses other settings and a second writer") {
  const fs::path dir = fresh_dir("gaitlab-it", "resume");
  std::ofstream(dir / "short.json") << R"({"task": {"episode_steps": 20}})";
  std::ofstream(dir / "longer.json") << R"({"task": {"episode_steps": 30}})";
  ChildProcess first({bin("hostd"), "train", "--steps", "100", "--config", (dir / "short.json").string(), "--quiet",
                      "--run-dir", (dir / "runs").string()});
  const std::optional<int> first_exit = first.wait_exit(60s);
  INFO("the first train said: " << first.err());
  REQUIRE(first_exit == 0);
  const auto run = run_dir_in(dir / "runs");
  REQUIRE(run);
  REQUIRE(read_jsonl(*run / "log.jsonl").size() == 5);
  // Episodes a crash logged after the last checkpoint, and a line torn by the kill.
  {
    std::ofstream log(*run / "log.jsonl", std::ios::app);
    log << R"({"episode": 5, "episode_return": 99})" << "\n" << R"({"episode": 6, "episode_return": 99})" << "\n";
    log << R"({"episode": 7, "epi)";
  }
  const std::string events = slurp(*run / "emulator.jsonl");
  REQUIRE_FALSE(events.empty());

  ChildProcess learner({bin("hostd"), "train", "--resume", run->string(), "--learner", "ars"});
  REQUIRE(learner.wait_exit(20s) == 2);
  CHECK_THAT(learner.err(), Catch::Contains("--learner ars") && Catch::Contains("dqn"));
  ChildProcess config({bin("hostd"), "train", "--resume", run->string(), "--config", (dir / "longer.json").string()});
  REQUIRE(config.wait_exit(20s) == 2);
  CHECK_THAT(config.err(), Catch::Contains("task.episode_steps") && Catch::Contains("30") && Catch::Contains("20"));
  CHECK(slurp(*run / "emulator.jsonl") == events);  // a refused resume touches nothing

  // The same config file agrees with the run, so it is accepted.
  ChildProcess resume({bin("hostd"), "train", "--resume", run->string(), "--steps", "200", "--config",
                       (dir / "short.json").string(), "--quiet"});
  REQUIRE(resume.wait_exit(60s) == 0);
  CHECK_THAT(resume.out(), Catch::Contains("episodes: 10"));
  const auto log = read_jsonl(*run / "log.jsonl");
  REQUIRE(log.size() == 10);
  for (size_t i = 0; i < log.size(); ++i) CHECK(log[i]["episode"] == i);
  CHECK(slurp(*run / "emulator.jsonl").rfind(events, 0) == 0);  // appended, not truncated

  ChildProcess holder({bin("hostd"), "train", "--resume", run->string(), "--steps", "10000000", "--quiet"});
  const std::string holder_pid = std::to_string(holder.pid());
  REQUIRE(eventually([&] { return slurp(*run / "lock") == holder_pid + "\n"; }, 20s));
  ChildProcess second({bin("hostd"), "train", "--resume", run->string(), "--quiet"});
  REQUIRE(second.wait_exit(20s) == 2);
  CHECK_THAT(second.err(), Catch::Contains("in use") && Catch::Contains("pid " + holder_pid));
  // Ctrl-C once it trains (while it connects, it would exit 130 instead).
  REQUIRE(eventually([&] { return read_jsonl(*run / "log.jsonl").size() > 10; }, 60s));
  holder.signal(SIGINT);
  REQUIRE(holder.wait_exit(30s) == 0);
  fs::remove_all(dir);
}

TEST_CASE("the checkpoint's directory is flushed after its rename, so a crash right after keeps it") {
  // tools/install-deps installs strace; without it this fails rather than passing unseen.
  REQUIRE(::access("/usr/bin/strace", X_OK) == 0);
  const fs::path dir = fresh_dir("gaitlab-it", "dirsync");
  const fs::path trace = dir / "trace.txt";
  ChildProcess train({"/usr/bin/strace", "-f", "-qq", "-o", trace.string(), "-e",
                      "trace=openat,rename,renameat,renameat2,fsync", bin("hostd"), "train", "--task", "walker",
                      "--learner", "dqn", "--steps", "50", "--quiet", "--run-dir", (dir / "runs").string()});
  REQUIRE(train.wait_exit(60s) == 0);
  std::ifstream in(trace);
  bool renamed = false;
  std::string dir_fd;
  bool synced = false;
  for (std::string line; std::getline(in, line);) {
    if (line.find("rename") != std::string::npos && line.find("latest.json.tmp") != std::string::npos) {
      renamed = true;
    } else if (renamed && line.find("openat(") != std::string::npos && line.find("/checkpoints\"") != std::string::npos &&
               line.find("O_DIRECTORY") != std::string::npos) {
      dir_fd = line.substr(line.rfind("= ") + 2);
    } else if (!dir_fd.empty() && line.find("fsync(" + dir_fd + ")") != std::string::npos) {
      synced = true;
      break;
    }
  }
  CHECK(renamed);
  CHECK_FALSE(dir_fd.empty());
  CHECK(synced);
  fs::remove_all(dir);
}

TEST_CASE("train --resume continues a run whose checkpoint holds its replay inline, as hostd wrote it before the sidecar") {
  const fs::path dir = fresh_dir("gaitlab-it", "inline-replay");
  ChildProcess first({bin("hostd"), "train", "--task", "walker", "--learner", "dqn", "--steps", "300", "--quiet",
                      "--run-dir", (dir / "runs").string()});
  REQUIRE(first.wait_exit(60s) == 0);
  const auto run = run_dir_in(dir / "runs");
  REQUIRE(run);
  // Rewrite the checkpoint in the old format: the records as base64 in latest.json, no sidecar.
  const fs::path checkpoints = *run / "checkpoints";
  nlohmann::json text = read_json(checkpoints / "latest.json");
  const std::string sidecar_name = text.at("blobs").at("file").get<std::string>();
  const std::string sidecar = slurp(checkpoints / sidecar_name);
  REQUIRE(sidecar.size() == text["blobs"]["bytes"].get<size_t>());
  nlohmann::json& records = text["agent"]["replay"]["records"];
  const auto offset = records.at("blob").at("offset").get<size_t>();
  const auto bytes = records.at("blob").at("bytes").get<size_t>();
  REQUIRE(offset + bytes <= sidecar.size());
  records = gaitlab::host::bytes_to_base64(sidecar.data() + offset, bytes);
  text.erase("blobs");
  std::ofstream(checkpoints / "latest.json", std::ios::trunc) << text.dump() << "\n";
  fs::remove(checkpoints / sidecar_name);
  REQUIRE(text["agent"]["replay"]["added"] == 300);

  ChildProcess resume({bin("hostd"), "train", "--resume", run->string(), "--steps", "600", "--quiet"});
  const std::optional<int> resumed = resume.wait_exit(60s);
  INFO("the resume said: " << resume.err());
  REQUIRE(resumed == 0);
  const nlohmann::json after = read_json(checkpoints / "latest.json");
  CHECK(after.contains("blobs"));
  CHECK(after["loop"]["total_steps"].get<int64_t>() >= 600);
  // The replay came back with the old run's transitions: it counts every step since the run began.
  CHECK(after["agent"]["replay"]["added"] == after["loop"]["total_steps"]);
  fs::remove_all(dir);
}
