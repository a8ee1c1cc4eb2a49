// gaitlab-emu: the emulated board on a pty, so hostd talks to it exactly as to /dev/ttyACM0.
//   gaitlab-emu --robot mega --pty PATH [--seed S] [--realtime] [--heartbeat-timeout-ms N]
//   gaitlab-emu bench --robot mega [--seconds S]
// Events go to stdout, one JSON object per line (emulator.hpp lists them).
#include <poll.h>

#include <CLI/CLI.hpp>
#include <iostream>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/frame.hpp"
#include "sim/emu/emulator.hpp"
#include "sim/emu/pty_port.hpp"

namespace {

using gaitlab::sim::EmuOptions;
using gaitlab::sim::Emulator;
namespace proto = gaitlab::proto;

using gaitlab::sim::print_event;
using gaitlab::sim::wall_now_s;

int run_pty(const EmuOptions& options, const std::string& link_path) {
  Emulator emu(options);  // may throw invalid_argument before anything is created
  emu.set_event_sink(print_event);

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

    uint8_t out[512];
    for (size_t n; (n = emu.take_for_host(out, sizeof out)) > 0;) port->write(out, n);
    port->flush();
  }

  print_event({{"event", "exit"}, {"signal", gaitlab::sim::SignalPipe::name(exit_signal)},
               {"sim_time_s", emu.sim_time_s()}});
  return 0;
}


int run_bench(const EmuOptions& options, double seconds) {
  Emulator emu(options);
  proto::FrameWriter writer;
  proto::Hello hello{proto::kProtocolVersion, proto::kSchemaHash, 1};
  gaitlab::sim::send_host_frame(emu, hello, writer);
  std::mt19937 rng(static_cast<uint32_t>(options.seed));
  std::uniform_int_distribution<int> joint(0, gaitlab::sim::MegaModel::kJoints - 1);
  std::uniform_int_distribution<int> sign(0, 1);
  uint8_t sink[4096];
  const uint64_t steps0 = emu.physics_steps();
  const double t0 = wall_now_s();
  double elapsed = 0.0;
  while (elapsed < seconds) {
    // One of the seed's 12 actions: a single motor, 10 steps either way.
    proto::JointCommand cmd{};
    cmd.mode = proto::CommandMode::RelativeSteps;
    cmd.count = gaitlab::sim::MegaModel::kJoints;
    cmd.targets[joint(rng)] = static_cast<int16_t>(sign(rng) ? 10 : -10);
    gaitlab::sim::send_host_frame(emu, cmd, writer);
    emu.advance(0.0);
    while (emu.take_for_host(sink, sizeof sink) > 0) {
    }
    proto::Heartbeat hb{};
    gaitlab::sim::send_host_frame(emu, hb, writer);
    elapsed = wall_now_s() - t0;
  }
  const double steps = static_cast<double>(emu.physics_steps() - steps0);
  const double dt = emu.model().dt();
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
  app.add_option("--robot", options.robot, "robot model (mega)");
  app.add_option("--pty", pty_path, "symlink to create for the pty's slave side");
  app.add_option("--seed", options.seed, "seed of the sensor noise");
  app.add_flag("--realtime", options.realtime, "physics follows the wall clock (default: lockstep)");
  app.add_option("--heartbeat-timeout-ms", options.heartbeat_timeout_ms, "node watchdog timeout")
      ->check(CLI::Range(50, 5000));

  EmuOptions bench_options;
  double bench_seconds = 3.0;
  CLI::App* bench = app.add_subcommand("bench", "measure simulation speed with commands flowing");
  bench->add_option("--robot", bench_options.robot, "robot model (mega)");
  bench->add_option("--seconds", bench_seconds, "wall seconds to run")->check(CLI::PositiveNumber);

  CLI11_PARSE(app, argc, argv);

  try {
    if (*bench) return run_bench(bench_options, bench_seconds);
    if (pty_path.empty()) {
      std::cerr << "gaitlab-emu: --pty PATH is required (see --help)\n";
      return 2;
    }
    return run_pty(options, pty_path);
  } catch (const std::invalid_argument& e) {
    std::cerr << "gaitlab-emu: " << e.what() << '\n';
    return 2;
  }
}
