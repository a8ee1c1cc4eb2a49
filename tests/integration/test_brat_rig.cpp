// The real brat-node binary against the emulated BRAT devices (gaitlab-emu --ssc32-pty / --i2c-socket),
// and hostd against brat-node over TCP: the Pi's whole path, with nothing but the servos, the
// controller and the sensor simulated.
#include <catch2/catch.hpp>

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "tests/integration/child_process.hpp"
#include "tests/integration/emulated_brat_config.hpp"
#include "tests/integration/test_support.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using gaitlab::test::bin;
using gaitlab::test::ChildProcess;
using gaitlab::test::eventually;
using gaitlab::test::port_after;
using gaitlab::test::write_emulated_brat_config;
using gaitlab::test::fresh_dir;

namespace {

// brat-node on a loopback port of its own choosing: the URL hosts reach it at.
std::string listen_url(ChildProcess& node) {
  const std::string marker = "host link on tcp://127.0.0.1:";
  REQUIRE(node.wait_stderr_contains(marker, 20s));
  return "tcp://127.0.0.1:" + std::to_string(port_after(node.err(), marker));
}

nlohmann::json last_truth(const fs::path& file) {
  std::ifstream in(file);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  return last.empty() ? nlohmann::json() : nlohmann::json::parse(last);
}

// The action of a posture policy, per joint: hips, knees and ankles bend a little, alternately.
constexpr std::array<double, 6> kPosture{0.5, -0.5, 0.5, -0.5, 0.5, -0.5};

// An ARS policy for brat-walk (3 accelerations in, 6 joint angles out): action j = kPosture[j] times
// the vertical acceleration, about 1 g. It moves every joint to a posture it can hold, and feels
// the robot through the sensor, so both paths must move the servos and keep the robot up alike.
void write_posture_policy(const fs::path& path) {
  nlohmann::json rows = nlohmann::json::array();
  for (double a : kPosture) rows.push_back(std::vector<double>{0.0, 0.0, a});
  std::ofstream(path) << nlohmann::json{{"learner", "ars"},       {"version", "V2-t"},
                                        {"obs_dim", 3},           {"action_dim", 6},
                                        {"weights", rows},        {"obs_mean", {0.0, 0.0, 0.0}},
                                        {"obs_std", {1.0, 1.0, 1.0}}}
                             .dump();
}

}  // namespace

TEST_CASE("brat-node drives the emulated SSC-32 and MPU6050 and hostd probes it, replays a policy and sees link loss hold the pose") {
  const fs::path dir = fresh_dir("gaitlab-rig", "path");
  const fs::path ssc32 = dir / "ssc32";
  const fs::path i2c = dir / "i2c.sock";
  const fs::path truth = dir / "truth.jsonl";
  ChildProcess emu({bin("gaitlab-emu"), "--robot", "brat", "--ssc32-pty", ssc32.string(), "--i2c-socket",
                    i2c.string(), "--truth", truth.string(), "--seed", "3"});
  REQUIRE(emu.wait_stdout_contains("\"listening\"", 20s));

  ChildProcess node({bin("brat-node"), "--config", write_emulated_brat_config(dir).string(), "--ssc32",
                     ssc32.string(), "--i2c", "unix:" + i2c.string(), "--listen", "tcp://127.0.0.1:0"});
  const std::string url = listen_url(node);

  // Handshake and one sample: the emulated MPU6050 reads about +1 g on Z standing level.
  nlohmann::json probe;
  REQUIRE(eventually(
      [&] {
        ChildProcess p({bin("hostd"), "probe", "--port", url, "--json", "--timeout-ms", "2000"});
        if (p.wait_exit(20s) != 0) return false;
        probe = nlohmann::json::parse(p.out());
        return true;
      },
      20s));
  INFO(probe.dump());
  CHECK(probe["capabilities"]["robot"] == "brat");
  CHECK(probe["capabilities"]["sensor"] == "mpu6050");
  CHECK(probe["capabilities"]["joint_count"] == 6);
  CHECK(probe["capabilities"]["joints"][0]["kind"] == "servo_us");
  CHECK(probe["sample"]["accel_g"][2].get<double>() == Approx(1.0).margin(0.1));
  CHECK(std::abs(probe["sample"]["accel_g"][0].get<double>()) < 0.1);

  // The same posture policy, through brat-node and in-process: both move the joints, hold the
  // posture without walking or falling, and pay the same energy for it.
  const fs::path policy = dir / "policy.json";
  write_posture_policy(policy);
  ChildProcess real({bin("hostd"), "eval", "--policy", policy.string(), "--task", "brat-walk", "--port", url,
                     "--truth", truth.string(), "--episodes", "1"});
  const auto real_exit = real.wait_exit(120s);
  INFO("hostd eval stderr:\n" << real.err() << "\nbrat-node stderr:\n" << node.err());
  REQUIRE(real_exit == 0);
  // The probe's exit left brat-node e-stopped: the run cleared it, so its commands really ran.
  CHECK(node.err().find("estop cleared") != std::string::npos);
  const auto via_node = nlohmann::json::parse(real.out());
  ChildProcess held({bin("hostd"), "probe", "--port", url, "--json", "--timeout-ms", "2000"});
  REQUIRE(held.wait_exit(20s) == 0);
  const auto positions = nlohmann::json::parse(held.out())["sample"]["positions"];
  INFO("positions after the run " << positions.dump());
  REQUIRE(positions.size() == kPosture.size());
  for (size_t j = 0; j < kPosture.size(); ++j) {
    CHECK((kPosture[j] > 0 ? positions[j].get<int>() > 1530 : positions[j].get<int>() < 1470));
  }
  ChildProcess sim({bin("hostd"), "eval", "--policy", policy.string(), "--task", "brat-walk", "--episodes", "1"});
  REQUIRE(sim.wait_exit(120s) == 0);
  const auto in_process = nlohmann::json::parse(sim.out());
  INFO(via_node.dump() << "\n" << in_process.dump());
  CHECK(via_node["falls"] == 0);
  CHECK(in_process["falls"] == 0);
  CHECK(via_node["steps"] == in_process["steps"]);
  CHECK(std::abs(via_node["distance_m"][0].get<double>()) < 0.02);
  CHECK(std::abs(in_process["distance_m"][0].get<double>()) < 0.02);
  CHECK(via_node["mean_return"].get<double>() < -0.001);  // the energy of the moves
  CHECK(in_process["mean_return"].get<double>() < -0.001);
  CHECK(via_node["mean_return"].get<double>() == Approx(in_process["mean_return"].get<double>()).margin(0.003));

  // hostd has gone: brat-node's watchdog fires and the servos hold the pose (the robot stays up).
  REQUIRE(eventually([&] { return node.err().find("link timeout") != std::string::npos; }, 10s));
  const double sim_t = last_truth(truth).value("sim_time_s", 0.0);
  REQUIRE(eventually([&] { return last_truth(truth).value("sim_time_s", 0.0) > sim_t + 1.0; }, 20s));
  const auto after = last_truth(truth);
  CHECK_FALSE(after["fallen"].get<bool>());
  CHECK(after["z"].get<double>() > 0.12);

  // The controller goes silent (the emulator is stopped): the next command is FAULT ControllerSilent.
  emu.signal(SIGSTOP);
  ChildProcess during({bin("hostd"), "probe", "--port", url, "--json", "--timeout-ms", "3000"});
  during.wait_exit(30s);
  CHECK(eventually([&] { return node.err().find("ControllerSilent") != std::string::npos ||
                                node.err().find("controller_silent") != std::string::npos; },
                   10s));
  emu.signal(SIGCONT);
  CHECK_FALSE(node.wait_exit(0ms).has_value());  // a silent controller is a fault, not a crash

  node.signal(SIGTERM);
  CHECK(node.wait_exit(10s) == 0);
  emu.signal(SIGTERM);
  CHECK(emu.wait_exit(10s) == 0);
  fs::remove_all(dir);
}

namespace {

size_t count_of(const std::string& text, const std::string& needle) {
  size_t n = 0;
  for (size_t pos = text.find(needle); pos != std::string::npos; pos = text.find(needle, pos + needle.size())) ++n;
  return n;
}

// One `hostd probe --json`: its exit code, and the parsed JSON when it succeeded.
struct ProbeResult {
  int exit_code = -1;
  nlohmann::json json;
  std::string err;
};
ProbeResult probe_once(const std::string& url) {
  ChildProcess p({bin("hostd"), "probe", "--port", url, "--json", "--timeout-ms", "2000"});
  ProbeResult r;
  r.exit_code = p.wait_exit(30s).value_or(-1);
  r.err = p.err();
  if (r.exit_code == 0) r.json = nlohmann::json::parse(p.out());
  return r;
}

}  // namespace

TEST_CASE("garbled SSC-32 replies make brat-node raise FAULT controller_silent for a malformed reply, not crash, and recover once they stop") {
  const fs::path dir = fresh_dir("gaitlab-rig", "garbled");
  const fs::path ssc32 = dir / "ssc32";
  const fs::path i2c = dir / "i2c.sock";
  ChildProcess emu({bin("gaitlab-emu"), "--robot", "brat", "--ssc32-pty", ssc32.string(), "--i2c-socket",
                    i2c.string(), "--seed", "5"});
  REQUIRE(emu.wait_stdout_contains("\"listening\"", 20s));
  CHECK(emu.out().find("\"ssc32_reply_fault\":\"none\"") != std::string::npos);

  ChildProcess node({bin("brat-node"), "--config", write_emulated_brat_config(dir).string(), "--ssc32",
                     ssc32.string(), "--i2c", "unix:" + i2c.string(), "--listen", "tcp://127.0.0.1:0"});
  const std::string url = listen_url(node);

  // A clean controller first: the probe's command completes with a sample.
  ProbeResult clean;
  REQUIRE(eventually([&] { return (clean = probe_once(url)).exit_code == 0; }, 30s));
  CHECK(clean.json["capabilities"]["robot"] == "brat");
  CHECK(node.err().find("malformed reply") == std::string::npos);
  // The probe has gone; wait for brat-node's watchdog so that its pose hold (which queries the
  // controller) happens before the fault, and the next query is the probe's own command.
  REQUIRE(eventually([&] { return node.err().find("link timeout") != std::string::npos; }, 10s));

  // Garbled on. hostd's session ends with an ESTOP, so brat-node is e-stopped and the probe's command
  // only reads the joints: its QP gets 0xFF bytes (2550 us) instead of pulses.
  emu.signal(SIGUSR1);
  REQUIRE(emu.wait_stdout_contains("{\"event\":\"ssc32_reply_fault\",\"mode\":\"garbled\"", 10s));
  const ProbeResult during = probe_once(url);
  INFO("brat-node stderr:\n" << node.err() << "\nhostd probe stderr:\n" << during.err);
  CHECK(eventually([&] { return node.err().find("ssc32: malformed reply") != std::string::npos; }, 10s));
  CHECK(eventually([&] { return node.err().find("fault: controller_silent") != std::string::npos; }, 10s));
  CHECK_FALSE(node.wait_exit(0ms).has_value());  // garbage is a fault, not a crash

  // Still garbled: a new session's command is faulted again (the host is told its positions are stale).
  const size_t faults_before = count_of(node.err(), "fault: controller_silent");
  (void)probe_once(url);
  CHECK(eventually([&] { return count_of(node.err(), "fault: controller_silent") > faults_before; }, 10s));
  CHECK_FALSE(node.wait_exit(0ms).has_value());

  // Garbled off: a new session (HELLO leaves Faulted; the node is still e-stopped) gets its sample,
  // and brat-node says the controller answers again.
  emu.signal(SIGUSR1);
  REQUIRE(emu.wait_stdout_contains("{\"event\":\"ssc32_reply_fault\",\"mode\":\"none\"", 10s));
  ProbeResult after;
  REQUIRE(eventually([&] { return (after = probe_once(url)).exit_code == 0; }, 30s));
  CHECK(after.json["sample"]["accel_g"][2].get<double>() == Approx(1.0).margin(0.1));
  CHECK(after.json["sample"]["positions"] == clean.json["sample"]["positions"]);  // read back, not garbage
  CHECK(eventually([&] { return node.err().find("ssc32: answering again") != std::string::npos; }, 10s));
  CHECK(count_of(node.err(), "ssc32: malformed reply") == 1);

  node.signal(SIGTERM);
  CHECK(node.wait_exit(10s) == 0);
  emu.signal(SIGTERM);
  CHECK(emu.wait_exit(10s) == 0);
  fs::remove_all(dir);
}

TEST_CASE("brat-node refuses to start against an SSC-32 whose VER reply is garbled or cut short") {
  struct Case {
    const char* mode;
    const char* why;
  };
  const Case c = GENERATE(Case{"garbled", "did not answer VER: malformed reply"},
                          Case{"short", "did not answer VER: no reply within the timeout"});
  INFO("--ssc32-reply-fault " << c.mode);
  const fs::path dir = fresh_dir("gaitlab-rig", std::string("bad-ver-") + c.mode);
  const fs::path ssc32 = dir / "ssc32";
  const fs::path i2c = dir / "i2c.sock";
  ChildProcess emu({bin("gaitlab-emu"), "--robot", "brat", "--ssc32-pty", ssc32.string(), "--i2c-socket",
                    i2c.string(), "--ssc32-reply-fault", c.mode});
  REQUIRE(emu.wait_stdout_contains("\"listening\"", 20s));
  CHECK(emu.out().find(std::string("\"ssc32_reply_fault\":\"") + c.mode + "\"") != std::string::npos);

  ChildProcess node({bin("brat-node"), "--ssc32", ssc32.string(), "--i2c", "unix:" + i2c.string(), "--listen",
                     "tcp://127.0.0.1:0"});
  CHECK(node.wait_exit(20s) == 1);
  CHECK(node.err().find(c.why) != std::string::npos);
  CHECK_FALSE(emu.wait_exit(0ms).has_value());

  emu.signal(SIGTERM);
  CHECK(emu.wait_exit(10s) == 0);
  fs::remove_all(dir);
}
