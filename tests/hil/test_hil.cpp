// hostd against the real Mega firmware on a simulated ATmega2560 (gaitlab-avr-sim): the same
// acceptance as the emulator's integration tests, with everything about the motors measured on
// the pins and in simulated time.
#include <catch2/catch.hpp>
#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <algorithm>
#include <optional>
#include <random>
#include <sstream>

#include "common/frame.hpp"
#include "sim/avr/avr_board.hpp"
#include "tests/integration/child_process.hpp"
#include "tests/integration/test_support.hpp"

using namespace gaitlab::test;
namespace fs = std::filesystem;

namespace {

const fs::path kElf = fs::path(GAITLAB_SOURCE_DIR) / "build-mega/firmware/mega/gaitlab-mega.elf";

void require_elf() {
  INFO("no firmware at " << kElf.string()
                         << ": build the firmware first: cmake --preset mega && cmake --build build-mega");
  REQUIRE(fs::exists(kElf));
}

std::vector<nlohmann::json> events(const std::string& out, const std::string& name) {
  std::vector<nlohmann::json> found;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    try {
      auto j = nlohmann::json::parse(line);
      if (j.value("event", "") == name) found.push_back(std::move(j));
    } catch (const nlohmann::json::exception&) {
    }
  }
  return found;
}

size_t count_events(const std::string& out, const std::string& name) { return events(out, name).size(); }

// hostd's heartbeats follow the wall clock, so the harness does too whenever hostd is attached: a
// simulation running ahead of the wall would see hostd as silent.
struct AvrSim {
  explicit AvrSim(const fs::path& dir, std::vector<std::string> extra = {})
      : pty(dir / "pty"), process(args(pty, std::move(extra))) {
    INFO(process.err());
    REQUIRE(process.wait_stdout_contains("\"listening\"", 10s));
  }
  static std::vector<std::string> args(const fs::path& pty, std::vector<std::string> extra) {
    std::vector<std::string> a = {bin("gaitlab-avr-sim"), "--elf", kElf.string(), "--pty", pty.string()};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  fs::path pty;
  ChildProcess process;
};

bool wait_for_file(const fs::path& root, const std::string& name, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (fs::exists(root)) {
      for (const auto& e : fs::recursive_directory_iterator(root)) {
        if (e.path().filename() == name && fs::file_size(e.path()) > 0) return true;
      }
    }
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

bool wait_readable(int fd, std::chrono::milliseconds timeout) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, static_cast<int>(timeout.count())) == 1 && (p.revents & POLLIN);
}

}  // namespace

TEST_CASE("gaitlab-avr-sim refuses a missing ELF and names it") {
  const fs::path dir = fresh_dir("gaitlab-hil", "noelf");
  ChildProcess sim({bin("gaitlab-avr-sim"), "--elf", (dir / "nope.elf").string(), "--pty", (dir / "pty").string()});
  REQUIRE(sim.wait_exit(10s) == 2);
  CHECK_THAT(sim.err(), Catch::Contains("nope.elf"));
  CHECK(!fs::exists(dir / "pty"));
  fs::remove_all(dir);
}

TEST_CASE("hostd probe against the simulated ATmega2560 prints robot mega, the firmware version and the reset cause") {
  require_elf();
  const fs::path dir = fresh_dir("gaitlab-hil", "probe");
  AvrSim sim(dir);
  ChildProcess probe({bin("hostd"), "probe", "--port", sim.pty.string(), "--json"});
  REQUIRE(probe.wait_exit(30s) == 0);
  INFO(probe.out() << probe.err());
  const auto j = nlohmann::json::parse(probe.out());
  CHECK(j["capabilities"]["robot"] == "mega");
  CHECK(j["capabilities"]["joint_count"] == 6);
  CHECK(j["capabilities"].contains("reset_cause"));
  CHECK(!j["capabilities"]["firmware_version"].get<std::string>().empty());
  // The harness saw the same CAPABILITIES on the wire.
  const auto sessions = events(sim.process.out(), "session");
  REQUIRE(!sessions.empty());
  CHECK(sessions.back().contains("reset_cause"));
  // The sensor read over the simulated TWI bus is the ODE model's: level, +X up (seed 002, Table I).
  CHECK(j["sample"]["accel_g"][0].get<double>() == Approx(1.0).margin(0.15));
  fs::remove_all(dir);
}

TEST_CASE("a short dqn training run through the simulated ATmega2560 exits 0") {
  require_elf();
  const fs::path dir = fresh_dir("gaitlab-hil", "train");
  AvrSim sim(dir);
  ChildProcess train({bin("hostd"), "train", "--robot", "mega", "--learner", "dqn", "--port", sim.pty.string(),
                      "--steps", "200", "--quiet", "--run-dir", (dir / "runs").string()});
  const auto code = train.wait_exit(300s);
  INFO(train.err() << sim.process.out().substr(0, 4000));
  REQUIRE(code == 0);
  CHECK(count_events(sim.process.out(), "session") >= 1);
  CHECK(count_events(sim.process.out(), "bad_sequence") == 0);
  CHECK(count_events(sim.process.out(), "rate_exceeded") == 0);
  CHECK(count_events(sim.process.out(), "crashed") == 0);
  CHECK(count_events(sim.process.out(), "reset") == 0);
  fs::remove_all(dir);
}

TEST_CASE("killing hostd makes the firmware de-energise the coils within 300 ms of simulated time") {
  require_elf();
  const fs::path dir = fresh_dir("gaitlab-hil", "kill");
  AvrSim sim(dir);
  ChildProcess train({bin("hostd"), "train", "--robot", "mega", "--learner", "dqn", "--port", sim.pty.string(),
                      "--steps", "10000000", "--quiet", "--run-dir", (dir / "runs").string()});
  REQUIRE(sim.process.wait_stdout_contains("\"session\"", 30s));
  // Training is under way once the first episode is logged; joints move between commands.
  REQUIRE(wait_for_file(dir / "runs", "log.jsonl", 120s));
  const size_t before = count_events(sim.process.out(), "link_timeout");
  train.signal(SIGKILL);
  REQUIRE(train.wait_exit(5s));
  REQUIRE(sim.process.wait_stdout(
      [&](const std::string& s) { return count_events(s, "link_timeout") > before; }, 10s));
  const auto timeout = events(sim.process.out(), "link_timeout").back();
  INFO(timeout.dump());
  CHECK(timeout["motors"] == "off");
  REQUIRE(timeout.contains("coils_off_ms"));
  CHECK(timeout["coils_off_ms"].get<double>() <= 300.0);
  CHECK(timeout["silent_ms"].get<double>() <= 300.0);
  // The joints really moved under hostd (so "off" is a change the firmware made, not the start state).
  sim.process.signal(SIGINT);
  REQUIRE(sim.process.wait_exit(10s) == 0);
  const auto exits = events(sim.process.out(), "exit");
  REQUIRE(exits.size() == 1);
  CHECK(exits[0]["half_steps_decoded"].get<int>() > 0);
  CHECK(exits[0]["bad_sequences"] == 0);
  fs::remove_all(dir);
}

TEST_CASE("garbage and single bit flips into the simulated UART are counted and the firmware keeps answering") {
  require_elf();
  const fs::path dir = fresh_dir("gaitlab-hil", "garbage");
  AvrSim sim(dir);
  const int fd = ::open(sim.pty.c_str(), O_RDWR | O_NOCTTY);
  REQUIRE(fd >= 0);
  // Like hostd, wait for the board's first bytes: before its USART is set up, input is lost, not
  // counted (a real UART with RXEN off ignores the line too).
  REQUIRE(wait_readable(fd, 10s));
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> byte(1, 255);
  // Random bursts, each ended by a delimiter so the firmware's receiver resynchronises.
  for (int k = 0; k < 5; ++k) {
    std::vector<uint8_t> junk(40);
    for (auto& b : junk) b = static_cast<uint8_t>(byte(rng));
    junk.push_back(0);
    REQUIRE(::write(fd, junk.data(), junk.size()) == static_cast<ssize_t>(junk.size()));
  }
  // Valid HEARTBEAT frames with one bit flipped: the CRC catches every single-bit error.
  gaitlab::proto::FrameWriter writer;
  int flips = 0;
  for (int k = 0; k < 5; ++k) {
    uint8_t frame[gaitlab::proto::kMaxWireFrame];
    const size_t n = writer.write(gaitlab::proto::Heartbeat{}, frame, sizeof frame);
    REQUIRE(n > 2);
    const size_t at = std::uniform_int_distribution<size_t>(0, n - 2)(rng);
    frame[at] ^= static_cast<uint8_t>(1u << (k % 8));
    if (frame[at] == 0) frame[at] = 0x80;  // a flip to the delimiter would split the frame in two
    REQUIRE(::write(fd, frame, n) == static_cast<ssize_t>(n));
    ++flips;
  }
  // The firmware's HEARTBEAT reports the drops; the harness turns the counter into bad_frame events.
  const auto counted = [&](const std::string& s) {
    const auto bad = events(s, "bad_frame");
    return !bad.empty() && bad.back()["count"].get<int>() >= 5 + flips;
  };
  {
    const bool ok = sim.process.wait_stdout(counted, 20s);
    INFO(sim.process.out());
    CHECK(ok);
  }
  ::close(fd);
  // Not crashed, not hung: the firmware still completes a handshake.
  ChildProcess probe({bin("hostd"), "probe", "--port", sim.pty.string(), "--json"});
  CHECK(probe.wait_exit(30s) == 0);
  CHECK(count_events(sim.process.out(), "crashed") == 0);
  CHECK(count_events(sim.process.out(), "reset") == 0);
  fs::remove_all(dir);
}

TEST_CASE("without an accelerometer on the bus the firmware reports a sensor fault") {
  require_elf();
  const fs::path dir = fresh_dir("gaitlab-hil", "noaccel");
  AvrSim sim(dir, {"--no-accel"});
  // The firmware checks DEVID at start-up or at the session's first sample; a probe covers both.
  ChildProcess probe({bin("hostd"), "probe", "--port", sim.pty.string(), "--json"});
  probe.wait_exit(30s);
  const auto has_sensor_fault = [](const std::string& s) {
    for (const auto& e : events(s, "fault")) {
      if (e["code"] == "sensor_missing" || e["code"] == "sensor_read") return true;
    }
    return false;
  };
  INFO(sim.process.out().substr(0, 4000));
  CHECK(sim.process.wait_stdout(has_sensor_fault, 20s));
  fs::remove_all(dir);
}

namespace {

// An in-process host for AvrBoard: frames in, frames out, on simulated time only.
struct InProcessHost {
  explicit InProcessHost(gaitlab::sim::AvrBoard& b) : board(b) {}
  template <typename T>
  void send(const T& msg) {
    uint8_t buf[gaitlab::proto::kMaxWireFrame];
    const size_t n = writer.write(msg, buf, sizeof buf);
    board.receive_from_host(buf, n);
  }
  // Runs in 10 ms slices with heartbeats every 100 ms until a frame of type T arrives.
  template <typename T>
  std::optional<T> run_until(double max_sim_s) {
    const double end = board.sim_time_s() + max_sim_s;
    int slice = 0;
    while (board.sim_time_s() < end && board.running()) {
      if (slice++ % 10 == 0) send(gaitlab::proto::Heartbeat{});
      board.run_for(0.01);
      uint8_t buf[256];
      for (size_t n; (n = board.take_for_host(buf, sizeof buf)) > 0;) {
        for (size_t i = 0; i < n; ++i) {
          T msg{};
          if (rx.push(buf[i]) && gaitlab::proto::decode_frame(rx.frame(), msg)) return msg;
        }
      }
    }
    return std::nullopt;
  }
  gaitlab::sim::AvrBoard& board;
  gaitlab::proto::FrameWriter writer;
  gaitlab::proto::FrameReceiver rx;
};

}  // namespace

TEST_CASE("the coil positions decoded from the pins agree with the positions the firmware reports") {
  require_elf();
  gaitlab::sim::AvrSimOptions options;
  options.elf_path = kElf.string();
  gaitlab::sim::AvrBoard board(options);
  InProcessHost host(board);
  board.run_for(0.3);
  host.send(gaitlab::proto::Hello{gaitlab::proto::kProtocolVersion, gaitlab::proto::kSchemaHash, 42, 0, {}});
  const auto caps = host.run_until<gaitlab::proto::Capabilities>(2.0);
  REQUIRE(caps);
  CHECK(caps->nonce_echo == 42);
  CHECK(board.sessions() == 1);

  gaitlab::proto::JointCommand cmd{};
  cmd.mode = gaitlab::proto::CommandMode::AbsoluteSteps;
  cmd.count = 6;
  const int16_t targets[6] = {40, -30, 20, -10, 25, -15};
  std::copy(std::begin(targets), std::end(targets), cmd.targets);
  host.send(cmd);
  const auto sample = host.run_until<gaitlab::proto::SensorSample>(3.0);
  REQUIRE(sample);
  REQUIRE(sample->joint_count == 6);
  for (int j = 0; j < 6; ++j) {
    INFO("joint " << j);
    CHECK(sample->positions[j] == targets[j]);
    // The firmware counts full steps of two half-steps; the harness counts what the coils did.
    CHECK(board.half_steps(j) == 2 * targets[j]);
    // The ODE hinge followed the decoded rotor (2048 full steps per turn).
    CHECK(board.model().joint_angle_rad(j) == Approx(targets[j] * 2.0 * 3.14159265358979 / 2048).margin(0.02));
  }
  CHECK(board.bad_sequences() == 0);
  CHECK(board.rate_violations() == 0);
  // The step ISR ran and the PB4 probe measured it.
  const auto& isr = board.isr_stats();
  CHECK(isr.count > 100);
  CHECK(isr.worst_cycles >= static_cast<uint64_t>(isr.mean_cycles()));
  CHECK(isr.mean_cycles() > 0.0);
}

TEST_CASE("a step rate limit below the firmware's rate is reported as rate_exceeded") {
  require_elf();
  gaitlab::sim::AvrSimOptions options;
  options.elf_path = kElf.string();
  options.max_half_steps_per_s = 100.0;  // far below the firmware's default of 1000 half-steps/s
  gaitlab::sim::AvrBoard board(options);
  std::vector<nlohmann::json> seen;
  board.set_event_sink([&](const nlohmann::json& e) { seen.push_back(e); });
  InProcessHost host(board);
  board.run_for(0.3);
  host.send(gaitlab::proto::Hello{gaitlab::proto::kProtocolVersion, gaitlab::proto::kSchemaHash, 7, 0, {}});
  REQUIRE(host.run_until<gaitlab::proto::Capabilities>(2.0));
  gaitlab::proto::JointCommand cmd{};
  cmd.mode = gaitlab::proto::CommandMode::RelativeSteps;
  cmd.count = 6;
  cmd.targets[1] = 100;
  host.send(cmd);
  REQUIRE(host.run_until<gaitlab::proto::SensorSample>(3.0));
  CHECK(board.rate_violations() > 0);
  const auto rate = std::find_if(seen.begin(), seen.end(), [](const auto& e) { return e["event"] == "rate_exceeded"; });
  REQUIRE(rate != seen.end());
  CHECK((*rate)["joint"] == 1);
  CHECK((*rate)["half_steps_per_s"].get<double>() > 100.0);
}

TEST_CASE("with the coils held, a silent host makes the firmware de-energise them within 300 ms") {
  // hostd-killed above ends with idle coils already released; holding them makes the watchdog the
  // only thing that can turn them off.
  require_elf();
  gaitlab::sim::AvrSimOptions options;
  options.elf_path = kElf.string();
  gaitlab::sim::AvrBoard board(options);
  InProcessHost host(board);
  board.run_for(0.3);
  host.send(gaitlab::proto::Hello{gaitlab::proto::kProtocolVersion, gaitlab::proto::kSchemaHash, 7, 0, {}});
  REQUIRE(host.run_until<gaitlab::proto::Capabilities>(2.0));
  host.send(gaitlab::proto::ConfigSet{gaitlab::proto::ConfigKey::HoldCoils, 1});
  const auto hold = host.run_until<gaitlab::proto::ConfigValue>(1.0);
  REQUIRE(hold);
  REQUIRE(hold->status == gaitlab::proto::Status::Ok);

  gaitlab::proto::JointCommand cmd{};
  cmd.mode = gaitlab::proto::CommandMode::RelativeSteps;
  cmd.count = 6;
  cmd.targets[1] = 20;
  host.send(cmd);
  REQUIRE(host.run_until<gaitlab::proto::SensorSample>(2.0));
  // From here on the host says nothing at all. The watchdog counts from the last frame it received,
  // which run_until may have sent up to 100 ms before the sample: speak once more, then fall silent.
  host.send(gaitlab::proto::Heartbeat{});
  const double silent_from = board.sim_time_s();
  board.run_for(0.2);
  CHECK(board.coils_energised());  // held, and the watchdog has not fired yet
  while (board.coils_energised() && board.sim_time_s() - silent_from < 1.0) board.run_for(0.001);
  const double off_after_ms = (board.sim_time_s() - silent_from) * 1000.0;
  INFO("coils off " << off_after_ms << " ms after the host fell silent");
  CHECK_FALSE(board.coils_energised());
  CHECK(off_after_ms >= 240.0);
  CHECK(off_after_ms <= 300.0);
}
