// gaitlab-emu: the emulated board on a pty, so hostd talks to it exactly as to /dev/ttyACM0.
//   gaitlab-emu --robot mega|brat --pty PATH [--seed S] [--realtime] [--heartbeat-timeout-ms N] [--pushes]
//               [--truth FILE]
//   gaitlab-emu --robot brat --ssc32-pty PATH --i2c-socket PATH [--wiring brat.json] [--truth FILE]
//               [--ssc32-reply-fault none|garbled|short|extra]
//   gaitlab-emu bench --robot mega|brat [--seconds S]
// The first form runs the node in-process; the second emulates the BRAT's devices (the SSC-32 on a
// pty, the MPU6050 on the I2C socket) for the real brat-node (docs/brat.md). Events go to stdout,
// one JSON object per line (emulator.hpp lists them); --truth appends the BRAT's ground truth
// (docs/brat.md) to FILE, one line per finished command (or every 20 ms of the device rig).
// In the device rig SIGUSR1 toggles the SSC-32's reply fault (docs/brat.md, "The SSC-32").
#include <poll.h>
#include <signal.h>

#include <CLI/CLI.hpp>
#include <iostream>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <fstream>

#include "common/frame.hpp"
#include "firmware/core/node.hpp"
#include "firmware/pi/brat_config.hpp"
#include "sim/devices/i2c_socket_server.hpp"
#include "sim/emu/brat_rig.hpp"
#include "sim/emu/emulator.hpp"
#include "sim/emu/pty_port.hpp"

namespace {

using gaitlab::sim::EmuOptions;
using gaitlab::sim::Emulator;
namespace proto = gaitlab::proto;

using gaitlab::sim::print_event;
using gaitlab::sim::wall_now_s;
using gaitlab::sim::Ssc32ReplyFault;

// SIGUSR1s received; only the handler writes it, the device loop compares it with what it applied.
volatile sig_atomic_t g_reply_fault_toggles = 0;
void on_reply_fault_toggle(int) { g_reply_fault_toggles = g_reply_fault_toggles + 1; }

void install_reply_fault_toggle() {
  struct sigaction sa {};
  sa.sa_handler = on_reply_fault_toggle;
  sigemptyset(&sa.sa_mask);
  // SA_RESTART: the signal must not fail a write to stdout or the pty halfway.
  sa.sa_flags = SA_RESTART;
  sigaction(SIGUSR1, &sa, nullptr);
}

void print_reply_fault(Ssc32ReplyFault fault, double sim_time_s) {
  print_event({{"event", "ssc32_reply_fault"}, {"mode", gaitlab::sim::ssc32_reply_fault_name(fault)},
               {"sim_time_s", sim_time_s}});
}

// Ground truth as JSON lines, each flushed before the bytes that follow it reach the host: a host
// that reads the file after a SAMPLE sees the truth of that sample.
class TruthLog {
 public:
  explicit TruthLog(const std::string& path) {
    if (path.empty()) return;
    out_.open(path, std::ios::app);
    if (!out_) throw std::runtime_error("--truth " + path + ": cannot be opened for appending");
  }
  bool enabled() const { return out_.is_open(); }
  void write(const nlohmann::json& line) {
    if (!out_.is_open()) return;
    out_ << line.dump() << '\n' << std::flush;
  }

 private:
  std::ofstream out_;
};

int run_pty(const EmuOptions& options, const std::string& link_path, const std::string& truth_path) {
  Emulator emu(options);  // may throw invalid_argument before anything is created
  emu.set_event_sink(print_event);
  TruthLog truth(truth_path);
  if (truth.enabled() && options.robot != "brat") {
    throw std::invalid_argument("--truth: only the brat has a ground-truth stream");
  }
  uint64_t truth_steps = emu.physics_steps();

  std::optional<gaitlab::sim::PtyPort> port;
  try {
    port.emplace(link_path);
  } catch (const std::runtime_error& e) {
    std::cerr << "gaitlab-emu: " << e.what() << '\n';
    return 1;
  }
  gaitlab::sim::SignalPipe signals;

  print_event({{"event", "listening"}, {"pty", port->slave_name()}, {"path", link_path}, {"robot", options.robot},
               {"seed", options.seed}, {"sim_time_s", emu.sim_time_s()}});

  double last_s = wall_now_s();
  int exit_signal = 0;
  while (exit_signal == 0) {
    pollfd fds[2] = {{port->master_fd(), POLLIN, 0}, {signals.fd(), POLLIN, 0}};
    poll(fds, 2, 2);
    if (fds[1].revents & POLLIN) exit_signal = signals.take();
    if (fds[0].revents & POLLIN) {
      uint8_t buf[512];
      for (size_t n; (n = port->read(buf, sizeof buf)) > 0;) emu.receive_from_host(buf, n);
    }
    const double now_s = wall_now_s();
    emu.advance(now_s - last_s);
    last_s = now_s;
    if (truth.enabled() && !emu.executing() && emu.physics_steps() != truth_steps) {
      truth_steps = emu.physics_steps();
      truth.write(gaitlab::sim::truth_json(emu.brat_model().truth()));
    }

    uint8_t out[512];
    for (size_t n; (n = emu.take_for_host(out, sizeof out)) > 0;) port->write(out, n);
    port->flush();
  }

  print_event({{"event", "exit"}, {"signal", gaitlab::sim::SignalPipe::name(exit_signal)},
               {"sim_time_s", emu.sim_time_s()}});
  return 0;
}

// The wiring the rig undoes: brat.json's channel map (brat-node's default when no file is named).
std::vector<gaitlab::pi::JointConfig> load_wiring(const std::string& path) {
  try {
    return (path.empty() ? gaitlab::pi::default_brat_config() : gaitlab::pi::load_brat_config(path)).joints;
  } catch (const gaitlab::pi::ConfigError& e) {
    throw std::invalid_argument(std::string("--wiring: ") + e.what());
  }
}

// `toggled_fault`: the fault SIGUSR1 switches on (and off again); `start_with_fault`: it is on from
// the start.
int run_brat_devices(const EmuOptions& options, const std::string& ssc32_path, const std::string& i2c_path,
                     const std::string& wiring_path, const std::string& truth_path,
                     Ssc32ReplyFault toggled_fault, bool start_with_fault) {
  gaitlab::sim::BratRig rig(load_wiring(wiring_path), options.seed);
  rig.set_ssc32_reply_fault(start_with_fault ? toggled_fault : Ssc32ReplyFault::None);
  TruthLog truth(truth_path);
  std::optional<gaitlab::sim::PtyPort> port;
  std::optional<gaitlab::sim::I2cSocketServer> i2c;
  try {
    port.emplace(ssc32_path);
    i2c.emplace(i2c_path);
  } catch (const std::runtime_error& e) {
    std::cerr << "gaitlab-emu: " << e.what() << '\n';
    return 1;
  }
  i2c->attach(gaitlab::sim::Mpu6050Registers::kAddress, rig.mpu6050());
  gaitlab::sim::SignalPipe signals;
  // Installed before "listening": whoever waits for that line may signal at once.
  install_reply_fault_toggle();
  sig_atomic_t toggles_applied = g_reply_fault_toggles;
  print_event({{"event", "listening"}, {"ssc32_pty", port->slave_name()}, {"ssc32_path", ssc32_path},
               {"i2c_socket", i2c_path}, {"robot", "brat"}, {"seed", options.seed}, {"sim_time_s", rig.sim_time_s()},
               {"ssc32_reply_fault", gaitlab::sim::ssc32_reply_fault_name(rig.ssc32_reply_fault())}});

  constexpr double kTruthPeriodS = 0.02;
  double last_s = wall_now_s();
  double last_truth_s = -kTruthPeriodS;
  int exit_signal = 0;
  bool steps_owed = false;
  while (exit_signal == 0) {
    std::vector<pollfd> fds = {{port->master_fd(), POLLIN, 0}, {signals.fd(), POLLIN, 0}};
    for (int fd : i2c->fds()) fds.push_back({fd, POLLIN, 0});
    poll(fds.data(), fds.size(), steps_owed ? 0 : 1);
    if (fds[1].revents & POLLIN) exit_signal = signals.take();
    // Applied before this round's bytes are read: a command sent after the event line is answered
    // in the new mode.
    for (const sig_atomic_t toggles = g_reply_fault_toggles; toggles_applied != toggles; ++toggles_applied) {
      const bool on = rig.ssc32_reply_fault() == Ssc32ReplyFault::None;
      rig.set_ssc32_reply_fault(on ? toggled_fault : Ssc32ReplyFault::None);
      print_reply_fault(rig.ssc32_reply_fault(), rig.sim_time_s());
    }
    uint8_t buf[512];
    // The devices answer what is asked before physics catches up: brat-node gives a reply 50 ms,
    // and a loaded machine can owe the physics more than that.
    for (size_t n; (n = port->read(buf, sizeof buf)) > 0;) rig.receive_ssc32(buf, n);
    const std::vector<uint8_t> out = rig.take_ssc32_output();
    if (!out.empty()) port->write(out.data(), out.size());
    port->flush();
    i2c->poll();
    const double now_s = wall_now_s();
    steps_owed = rig.advance(now_s - last_s);
    last_s = now_s;
    if (truth.enabled() && rig.sim_time_s() - last_truth_s >= kTruthPeriodS) {
      last_truth_s = rig.sim_time_s();
      truth.write(gaitlab::sim::truth_json(rig.truth()));
    }
  }
  print_event({{"event", "exit"}, {"signal", gaitlab::sim::SignalPipe::name(exit_signal)},
               {"sim_time_s", rig.sim_time_s()}});
  return 0;
}

int run_bench(const EmuOptions& options, double seconds) {
  Emulator emu(options);
  proto::FrameWriter writer;
  proto::Hello hello{proto::kProtocolVersion, proto::kSchemaHash, 1, 0, {}};
  gaitlab::sim::send_host_frame(emu, hello, writer);
  std::mt19937 rng(static_cast<uint32_t>(options.seed));
  std::uniform_int_distribution<int> joint(0, gaitlab::sim::MegaModel::kJoints - 1);
  std::uniform_int_distribution<int> sign(0, 1);
  std::uniform_int_distribution<int> pulse(1300, 1700);
  const bool brat = options.robot == "brat";
  uint8_t sink[4096];
  const uint64_t steps0 = emu.physics_steps();
  const double t0 = wall_now_s();
  double elapsed = 0.0;
  while (elapsed < seconds) {
    proto::JointCommand cmd{};
    cmd.count = gaitlab::sim::MegaModel::kJoints;
    if (brat) {
      // A brat-walk action: six absolute pulses over 100 ms.
      cmd.mode = proto::CommandMode::AbsoluteMicros;
      cmd.duration_ms = 100;
      for (int j = 0; j < cmd.count; ++j) cmd.targets[j] = static_cast<int16_t>(pulse(rng));
    } else {
      // One of the seed's 12 actions: a single motor, 10 steps either way.
      cmd.mode = proto::CommandMode::RelativeSteps;
      cmd.targets[joint(rng)] = static_cast<int16_t>(sign(rng) ? 10 : -10);
    }
    gaitlab::sim::send_host_frame(emu, cmd, writer);
    emu.advance(0.0);
    while (emu.take_for_host(sink, sizeof sink) > 0) {
    }
    proto::Heartbeat hb{};
    gaitlab::sim::send_host_frame(emu, hb, writer);
    elapsed = wall_now_s() - t0;
  }
  const double steps = static_cast<double>(emu.physics_steps() - steps0);
  const double dt = emu.physics_dt_s();
  nlohmann::json out = {{"bench", "emu"},
                        {"robot", options.robot},
                        {"physics_dt_s", dt},
                        {"sim_steps_per_s", steps / elapsed},
                        {"realtime_factor", steps * dt / elapsed}};
  std::cout << out.dump() << '\n' << std::flush;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gaitlab-emu: an emulated gaitlab board on a pty"};
  EmuOptions options;
  std::string pty_path;
  std::string truth_path;
  std::string ssc32_path;
  std::string i2c_path;
  std::string wiring_path;
  std::string reply_fault_name;
  app.add_option("--robot", options.robot, "robot model (mega, brat)");
  app.add_option("--pty", pty_path, "symlink to create for the pty's slave side (the node in-process)");
  app.add_option("--ssc32-pty", ssc32_path, "brat devices: symlink for the emulated SSC-32's pty");
  app.add_option("--i2c-socket", i2c_path, "brat devices: unix socket serving the emulated MPU6050");
  app.add_option("--wiring", wiring_path, "brat devices: brat.json whose channel map to undo (default: built in)");
  app.add_option("--ssc32-reply-fault", reply_fault_name,
                 "brat devices: the emulated SSC-32 answers Q, QP and VER wrongly from the start: garbled "
                 "(right length, impossible bytes), short (last byte missing) or extra (junk appended); "
                 "SIGUSR1 toggles it off and on again (without this flag SIGUSR1 toggles garbled), "
                 "printing {\"event\":\"ssc32_reply_fault\",\"mode\":...}")
      ->check(CLI::IsMember({"none", "garbled", "short", "extra"}));
  app.add_option("--truth", truth_path, "brat: append ground truth (JSON lines) to this file");
  app.add_option("--seed", options.seed, "seed of the sensor noise");
  app.add_flag("--realtime", options.realtime, "physics follows the wall clock (default: lockstep)");
  app.add_flag("--pushes", options.pushes, "mega: the world pushes the robot's body now and then (sim/mega/push_schedule.hpp)");
  app.add_option("--heartbeat-timeout-ms", options.heartbeat_timeout_ms,
                 "the node's default watchdog timeout (the board's bound applies: 50..300 ms)")
      ->check(CLI::Range(gaitlab::node::kMinHeartbeatTimeoutMs, gaitlab::node::kMaxHeartbeatTimeoutMs));

  EmuOptions bench_options;
  double bench_seconds = 3.0;
  CLI::App* bench = app.add_subcommand("bench", "measure simulation speed with commands flowing");
  bench->add_option("--robot", bench_options.robot, "robot model (mega, brat)");
  bench->add_option("--seconds", bench_seconds, "wall seconds to run")->check(CLI::PositiveNumber);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help exits 0; CLI11's own failure codes (104, 105, ...) mean nothing to a caller: a bad
    // command line is 2, as everywhere in the project.
    return app.exit(e) == 0 ? 0 : 2;
  }

  try {
    if (*bench) {
      Emulator check(bench_options);  // names an unknown robot before the bench starts
      return run_bench(bench_options, bench_seconds);
    }
    if (!ssc32_path.empty() || !i2c_path.empty()) {
      if (options.robot != "brat" || ssc32_path.empty() || i2c_path.empty() || !pty_path.empty()) {
        std::cerr << "gaitlab-emu: --ssc32-pty and --i2c-socket go together, with --robot brat and without --pty\n";
        return 2;
      }
      const Ssc32ReplyFault start_fault =
          gaitlab::sim::parse_ssc32_reply_fault(reply_fault_name).value_or(Ssc32ReplyFault::None);
      const bool start_with_fault = start_fault != Ssc32ReplyFault::None;
      return run_brat_devices(options, ssc32_path, i2c_path, wiring_path, truth_path,
                              start_with_fault ? start_fault : Ssc32ReplyFault::Garbled, start_with_fault);
    }
    if (!reply_fault_name.empty()) {
      std::cerr << "gaitlab-emu: --ssc32-reply-fault needs the brat devices (--ssc32-pty and --i2c-socket)\n";
      return 2;
    }
    if (pty_path.empty()) {
      std::cerr << "gaitlab-emu: --pty PATH (or, for the brat, --ssc32-pty and --i2c-socket) is required (see --help)\n";
      return 2;
    }
    return run_pty(options, pty_path, truth_path);
  } catch (const std::invalid_argument& e) {
    std::cerr << "gaitlab-emu: " << e.what() << '\n';
    return 2;
  } catch (const std::runtime_error& e) {
    std::cerr << "gaitlab-emu: " << e.what() << '\n';
    return 1;
  }
}
