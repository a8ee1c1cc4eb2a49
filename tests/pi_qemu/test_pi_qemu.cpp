// The Raspberry Pi cross build (build-pi/, preset pi) seen from the default build: its programs are
// 32-bit ARM, and its tests and brat-node's self-test pass under qemu-arm. A missing build-pi is a
// failure, not a skip: CI (tools/test) builds it before running this.
#include <catch2/catch.hpp>

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "tests/integration/child_process.hpp"
#include "tests/integration/emulated_brat_config.hpp"
#include "tests/integration/test_support.hpp"
#include "tests/pi_qemu/elf_header.hpp"

namespace {

namespace fs = std::filesystem;
using gaitlab::test::ChildProcess;
using gaitlab::test::eventually;
using gaitlab::test::port_after;
using gaitlab::test::fresh_dir;
using gaitlab::test::read_elf_header;

const std::string kPiBuildDir = GAITLAB_PI_BUILD_DIR;
const std::string kHowToBuild =
    "run `cmake --preset pi && cmake --build --preset pi` in " GAITLAB_SOURCE_DIR " first";
// qemu runs the ARM code several times slower than native; a whole test binary takes seconds.
constexpr auto kQemuTimeout = std::chrono::seconds(300);

void require_pi_program(const std::string& path) {
  INFO("the Pi cross build is missing " << path << ": " << kHowToBuild);
  REQUIRE(fs::is_regular_file(path));
}

void require_qemu() {
  INFO("qemu-arm was not found when this build was configured: run tools/install-deps (qemu-user)");
  REQUIRE(std::string(GAITLAB_QEMU_ARM) != "");
}

struct QemuRun {
  int exit_code;
  std::string out, err;
};

std::vector<std::string> qemu_argv(const std::string& program, const std::vector<std::string>& args) {
  std::vector<std::string> argv{GAITLAB_QEMU_ARM, "-L", GAITLAB_ARM_SYSROOT, program};
  argv.insert(argv.end(), args.begin(), args.end());
  return argv;
}

QemuRun run_under_qemu(const std::string& program, std::vector<std::string> args) {
  ChildProcess child(qemu_argv(program, args));
  const auto code = child.wait_exit(kQemuTimeout);
  INFO(program << " under qemu-arm did not finish within " << kQemuTimeout.count() << " s");
  REQUIRE(code.has_value());
  return {*code, child.out(), child.err()};
}

void require_arm_elf(const std::string& path) {
  require_pi_program(path);
  const auto h = read_elf_header(path);
  INFO(path << " is not an ELF file");
  REQUIRE(h.has_value());
  INFO(path << ": class " << h->elf_class << ", data " << h->data << ", e_machine " << h->machine);
  CHECK(h->elf_class == gaitlab::test::kElfClass32);
  CHECK(h->data == gaitlab::test::kElfDataLittle);
  CHECK(h->machine == gaitlab::test::kElfMachineArm);
}

const std::string kPiHostd = kPiBuildDir + "/bin/hostd";

std::optional<fs::path> only_subdir(const fs::path& root) {
  std::optional<fs::path> found;
  if (!fs::is_directory(root)) return found;
  for (const auto& e : fs::directory_iterator(root)) {
    if (!e.is_directory()) continue;
    if (found) return std::nullopt;
    found = e.path();
  }
  return found;
}

}  // namespace

TEST_CASE("the ELF reader tells this host test binary apart from an ARM one") {
  const auto self = read_elf_header("/proc/self/exe");
  REQUIRE(self.has_value());
#if defined(__x86_64__)
  CHECK(self->machine == gaitlab::test::kElfMachineX86_64);
#endif
  CHECK(self->machine != gaitlab::test::kElfMachineArm);
  CHECK_FALSE(read_elf_header(GAITLAB_SOURCE_DIR "/CMakeLists.txt").has_value());
  CHECK_FALSE(read_elf_header(GAITLAB_SOURCE_DIR "/no/such/file").has_value());
}

TEST_CASE("the pi build's test programs are 32-bit little-endian ARM executables") {
  INFO("no Pi cross build at " << kPiBuildDir << ": " << kHowToBuild);
  REQUIRE(fs::is_directory(kPiBuildDir));
  require_arm_elf(kPiBuildDir + "/tests/test_protocol");
  require_arm_elf(kPiBuildDir + "/tests/test_node");
}

TEST_CASE("the ARM protocol tests pass under qemu-arm") {
  require_qemu();
  const std::string program = kPiBuildDir + "/tests/test_protocol";
  require_pi_program(program);
  const auto run = run_under_qemu(program, {});
  INFO(run.out << run.err);
  CHECK(run.exit_code == 0);
  CHECK(run.out.find("All tests passed") != std::string::npos);
}

TEST_CASE("the ARM node core tests pass under qemu-arm") {
  require_qemu();
  const std::string program = kPiBuildDir + "/tests/test_node";
  require_pi_program(program);
  const auto run = run_under_qemu(program, {});
  INFO(run.out << run.err);
  CHECK(run.exit_code == 0);
  CHECK(run.out.find("All tests passed") != std::string::npos);
}

TEST_CASE("the ARM brat-node passes its self-test under qemu-arm") {
  const std::string program = kPiBuildDir + "/bin/brat-node";
  require_qemu();
  INFO(program << " is missing: " << kHowToBuild);
  REQUIRE(fs::is_regular_file(program));
  require_arm_elf(program);
  const auto run = run_under_qemu(program, {"--self-test"});
  INFO(run.out << run.err);
  CHECK(run.exit_code == 0);
}

TEST_CASE("the pi build's hostd is a 32-bit ARM executable that answers --help under qemu-arm") {
  require_qemu();
  require_arm_elf(kPiHostd);
  const auto run = run_under_qemu(kPiHostd, {"--help"});
  INFO(run.out << run.err);
  CHECK(run.exit_code == 0);
  for (const char* sub : {"train", "eval", "probe", "bench"}) CHECK(run.out.find(sub) != std::string::npos);
}

TEST_CASE("the ARM hostd runs bench neat-xor under qemu-arm and prints one JSON object") {
  require_qemu();
  require_pi_program(kPiHostd);
  const auto run = run_under_qemu(kPiHostd, {"bench", "neat-xor", "--seeds", "2"});
  INFO(run.out << run.err);
  REQUIRE(run.exit_code == 0);
  const auto j = nlohmann::json::parse(run.out);
  CHECK(j["bench"] == "neat-xor");
}

TEST_CASE("the ARM hostd refuses what needs the emulator with exit code 2, naming the request, and writes no run") {
  require_qemu();
  require_pi_program(kPiHostd);
  const fs::path runs = fresh_dir("gaitlab-piqemu", "refusals");
  struct Refusal {
    std::vector<std::string> args;
    std::string names;
  };
  const std::vector<Refusal> refusals = {
      {{"train", "--task", "walker", "--learner", "neat", "--run-dir", runs.string()}, "task \"walker\""},
      {{"train", "--robot", "mega", "--emulate", "--run-dir", runs.string()}, "--emulate"},
      {{"train", "--robot", "brat", "--learner", "neat", "--run-dir", runs.string()}, "in-process"},
      {{"bench", "walker-steps"}, "bench \"walker-steps\""},
      {{"compare", "--seeds", "1", "--run-dir", runs.string()}, "compare"},
  };
  for (const auto& r : refusals) {
    const auto run = run_under_qemu(kPiHostd, r.args);
    INFO("hostd " << r.args[0] << " " << r.args[1] << ": " << run.out << run.err);
    CHECK(run.exit_code == 2);
    CHECK(run.err.find(r.names) != std::string::npos);
    CHECK(run.err.find("built without it (the Pi build)") != std::string::npos);
  }
  CHECK(fs::is_empty(runs));
  fs::remove_all(runs);
}

// The Pi's whole path with only the devices simulated: the native gaitlab-emu serves the SSC-32 on a
// pty and the MPU6050 on a socket, the ARM brat-node drives them, the ARM hostd trains NEAT on it.
TEST_CASE("the ARM hostd probes the ARM brat-node over TCP, trains neat on it leaving policy.json, and resumes") {
  require_qemu();
  require_pi_program(kPiHostd);
  const std::string node_program = kPiBuildDir + "/bin/brat-node";
  require_pi_program(node_program);
  const fs::path dir = fresh_dir("gaitlab-piqemu", "rig");
  const fs::path ssc32 = dir / "ssc32";
  const fs::path i2c = dir / "i2c.sock";
  ChildProcess emu({gaitlab::test::bin("gaitlab-emu"), "--robot", "brat", "--ssc32-pty", ssc32.string(),
                    "--i2c-socket", i2c.string(), "--seed", "3"});
  REQUIRE(emu.wait_stdout_contains("\"listening\"", std::chrono::seconds(20)));

  ChildProcess node(qemu_argv(node_program, {"--config", gaitlab::test::write_emulated_brat_config(dir).string(),
                                             "--ssc32", ssc32.string(), "--i2c", "unix:" + i2c.string(),
                                             "--listen", "tcp://127.0.0.1:0"}));
  const std::string marker = "host link on tcp://127.0.0.1:";
  REQUIRE(node.wait_stderr_contains(marker, std::chrono::seconds(60)));
  const std::string url = "tcp://127.0.0.1:" + std::to_string(port_after(node.err(), marker));

  nlohmann::json probe;
  const bool probed = eventually(
      [&] {
        ChildProcess p(qemu_argv(kPiHostd, {"probe", "--port", url, "--json", "--timeout-ms", "5000"}));
        if (p.wait_exit(std::chrono::seconds(60)) != 0) return false;
        probe = nlohmann::json::parse(p.out());
        return true;
      },
      std::chrono::seconds(120));
  INFO("brat-node: " << node.err());
  REQUIRE(probed);
  INFO(probe.dump());
  CHECK(probe["capabilities"]["robot"] == "brat");
  CHECK(probe["capabilities"]["joint_count"] == 6);

  std::ofstream(dir / "small.json") << R"({"neat": {"population_size": 4}, "task": {"episode_steps": 5}})";
  const fs::path runs = dir / "runs";
  ChildProcess train(qemu_argv(kPiHostd, {"train", "--robot", "brat", "--learner", "neat", "--port", url,
                                          "--generations", "1", "--config", (dir / "small.json").string(),
                                          "--quiet", "--run-dir", runs.string()}));
  const auto code = train.wait_exit(kQemuTimeout);
  INFO("hostd train: " << train.out() << train.err());
  REQUIRE(code == 0);
  const auto run = only_subdir(runs);
  REQUIRE(run);
  CHECK(run->filename().string().rfind("brat-walk__neat__1__", 0) == 0);
  const auto policy = nlohmann::json::parse(std::ifstream(*run / "policy.json"));
  CHECK(policy["learner"] == "neat");
  const auto config = nlohmann::json::parse(std::ifstream(*run / "config.json"));
  CHECK(config["run"]["backend"] == "port");
  // One generation: one log line, every genome of the population rolled out on the robot.
  std::ifstream log_in(*run / "log.jsonl");
  std::vector<nlohmann::json> log;
  for (std::string line; std::getline(log_in, line);) {
    if (!line.empty()) log.push_back(nlohmann::json::parse(line));
  }
  REQUIRE(log.size() == 1);
  CHECK(log[0]["rollouts"] == 4);

  // --resume continues from the checkpoint on the same link: one more generation, one more line.
  ChildProcess resume(qemu_argv(kPiHostd, {"train", "--resume", run->string(), "--port", url, "--generations", "2",
                                           "--quiet"}));
  const auto resumed = resume.wait_exit(kQemuTimeout);
  INFO("hostd train --resume: " << resume.out() << resume.err());
  REQUIRE(resumed == 0);
  std::ifstream resumed_log(*run / "log.jsonl");
  int lines = 0;
  for (std::string line; std::getline(resumed_log, line);) lines += line.empty() ? 0 : 1;
  CHECK(lines == 2);

  node.signal(SIGTERM);
  CHECK(node.wait_exit(std::chrono::seconds(30)) == 0);
  emu.signal(SIGTERM);
  CHECK(emu.wait_exit(std::chrono::seconds(10)) == 0);
  fs::remove_all(dir);
}
