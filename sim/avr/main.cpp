// gaitlab-avr-sim: the real Mega firmware on a simulated ATmega2560, on a pty like gaitlab-emu.
//   gaitlab-avr-sim --elf FILE --pty PATH [--seed S] [--fast] [--no-accel] [--max-step-rate HZ]
//   gaitlab-avr-sim bench --elf FILE [--seconds S]
//   gaitlab-avr-sim cycles --elf FILE          (firmware_cycles.hpp: CPU cycles per frame, max command rate)
// Events go to stdout, one JSON object per line (avr_board.hpp lists them).
#include <poll.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <random>
#include <stdexcept>
#include <string>

#include "common/frame.hpp"
#include "sim/avr/avr_board.hpp"
#include "sim/avr/firmware_cycles.hpp"
#include "sim/emu/pty_port.hpp"

namespace {

using gaitlab::sim::AvrBoard;
using gaitlab::sim::AvrSimOptions;
namespace proto = gaitlab::proto;

// Host I/O is checked once per simulated millisecond (25 byte times at 250000 baud); the bytes wait
// on the simulated wire, which delivers them at the line rate.
constexpr double kSliceS = 0.001;
// What the wire may hold before the harness stops reading the pty: a serial port pushes back on its
// writer (the pty's own buffer fills and write() blocks) rather than queueing without bound.
constexpr size_t kMaxRxBacklog = 4096;

int run_pty(const AvrSimOptions& options, const std::string& link_path, bool realtime) {
  AvrBoard board(options);
  board.set_event_sink(gaitlab::sim::print_event);
  gaitlab::sim::PtyPort port(link_path);
  gaitlab::sim::SignalPipe signals;
  gaitlab::sim::print_event({{"event", "listening"}, {"pty", port.slave_name()}, {"path", link_path},
                             {"robot", "mega"}, {"elf", options.elf_path}, {"seed", options.seed},
                             {"realtime", realtime}, {"sim_time_s", board.sim_time_s()}});

  const double wall0 = gaitlab::sim::wall_now_s();
  const double sim0 = board.sim_time_s();
  int exit_signal = 0;
  while (exit_signal == 0) {
    // Lockstep: never wait, the AVR always runs. Realtime: wait for the wall clock, but wake for
    // host bytes as soon as they come.
    int timeout_ms = 0;
    if (realtime) {
      const double ahead_s = (board.sim_time_s() - sim0) - (gaitlab::sim::wall_now_s() - wall0);
      timeout_ms = ahead_s > 0.0 ? std::min(static_cast<int>(ahead_s * 1000.0), 10) : 0;
    }
    const short want_host = board.rx_backlog() < kMaxRxBacklog ? POLLIN : 0;
    pollfd fds[2] = {{port.master_fd(), want_host, 0}, {signals.fd(), POLLIN, 0}};
    poll(fds, 2, timeout_ms);
    if (fds[1].revents & POLLIN) exit_signal = signals.take();
    uint8_t buf[512];
    for (size_t n; (fds[0].revents & POLLIN) && board.rx_backlog() < kMaxRxBacklog && (n = port.read(buf, sizeof buf)) > 0;) {
      board.receive_from_host(buf, n);
    }
    if (realtime && (board.sim_time_s() - sim0) > (gaitlab::sim::wall_now_s() - wall0)) continue;
    if (!board.run_for(kSliceS)) break;  // crashed: the event says so; keep nothing running
    for (size_t n; (n = board.take_for_host(buf, sizeof buf)) > 0;) port.write(buf, n);
    port.flush();
  }
  gaitlab::sim::print_event({{"event", "exit"},
                             {"signal", exit_signal ? gaitlab::sim::SignalPipe::name(exit_signal) : "none"},
                             {"sim_time_s", board.sim_time_s()},
                             {"half_steps_decoded", board.half_steps_decoded()},
                             {"bad_sequences", board.bad_sequences()},
                             {"rate_violations", board.rate_violations()},
                             {"resets", board.resets()},
                             {"rx_bytes_lost", board.rx_bytes_lost()},
                             {"rx_bytes_ignored", board.rx_bytes_ignored()}});
  return board.running() ? 0 : 1;
}


// An in-process host: HELLO, then the seed's actions (one motor, 10 steps either way) every 50 ms
// and heartbeats every 100 ms of simulated time, so the firmware runs as it would under training.
int run_bench(const AvrSimOptions& options, double seconds) {
  AvrBoard board(options);
  uint64_t faults = 0;
  board.set_event_sink([&](const nlohmann::json& e) {
    if (e["event"] == "fault" || e["event"] == "link_timeout") ++faults;
  });
  proto::FrameWriter writer;
  std::mt19937 rng(static_cast<uint32_t>(options.seed));
  std::uniform_int_distribution<int> joint(0, gaitlab::sim::MegaModel::kJoints - 1);
  std::uniform_int_distribution<int> sign(0, 1);
  uint8_t sink[512];
  // The board talks first after reset (SPEC §6: hostd waits for its first heartbeat).
  board.run_for(0.3);
  gaitlab::sim::send_host_frame(board, proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, 1, 0, {}}, writer);
  const uint64_t cycles0 = board.cycles();
  const double sim0 = board.sim_time_s();
  const double t0 = gaitlab::sim::wall_now_s();
  double elapsed = 0.0;
  int tick = 0;
  while (elapsed < seconds && board.running()) {
    if (tick % 2 == 0) gaitlab::sim::send_host_frame(board, proto::Heartbeat{}, writer);
    proto::JointCommand cmd{};
    cmd.mode = proto::CommandMode::RelativeSteps;
    cmd.count = gaitlab::sim::MegaModel::kJoints;
    cmd.targets[joint(rng)] = static_cast<int16_t>(sign(rng) ? 10 : -10);
    gaitlab::sim::send_host_frame(board, cmd, writer);
    board.run_for(0.05);
    while (board.take_for_host(sink, sizeof sink) > 0) {
    }
    ++tick;
    elapsed = gaitlab::sim::wall_now_s() - t0;
  }
  const double sim_s = board.sim_time_s() - sim0;
  const auto& isr = board.isr_stats();
  nlohmann::json out = {{"bench", "avr-sim"},
                        {"elf", options.elf_path},
                        {"wall_s", elapsed},
                        {"sim_s", sim_s},
                        {"sim_to_real", sim_s / elapsed},
                        {"slower_than_realtime", sim_s < elapsed},
                        {"mcu_mhz_effective", static_cast<double>(board.cycles() - cycles0) / elapsed / 1e6},
                        {"step_isr_count", isr.count},
                        {"step_isr_worst_cycles", isr.worst_cycles},
                        {"step_isr_mean_cycles", isr.mean_cycles()},
                        {"sessions", board.sessions()},
                        {"faults", faults},
                        {"half_steps_decoded", board.half_steps_decoded()},
                        {"bad_sequences", board.bad_sequences()},
                        {"rate_violations", board.rate_violations()}};
  std::cout << out.dump() << '\n' << std::flush;
  return board.running() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gaitlab-avr-sim: the real Mega firmware ELF on a simulated ATmega2560, on a pty"};
  AvrSimOptions options;
  std::string pty_path;
  bool fast = false;
  bool no_accel = false;
  app.add_option("--elf", options.elf_path, "firmware ELF (build-mega/firmware/mega/gaitlab-mega.elf)");
  app.add_option("--pty", pty_path, "symlink to create for the pty's slave side");
  app.add_option("--seed", options.seed, "seed of the sensor noise");
  // Paced by default: hostd's heartbeats follow the wall clock, so an MCU running ahead of it would
  // see a healthy host as silent and stop its motors.
  app.add_flag("--fast", fast, "run as fast as the CPU allows instead of at the wall clock's pace");
  app.add_flag("--no-accel", no_accel, "no ADXL345 on the bus (nobody ACKs 0x53)");
  app.add_option("--max-step-rate", options.max_half_steps_per_s, "rate_exceeded above this many half-steps/s")
      ->check(CLI::PositiveNumber);

  AvrSimOptions bench_options;
  double bench_seconds = 3.0;
  CLI::App* bench = app.add_subcommand("bench", "measure simulation speed and the step ISR with commands flowing");
  bench->add_option("--elf", bench_options.elf_path, "firmware ELF")->required();
  bench->add_option("--seconds", bench_seconds, "wall seconds to run")->check(CLI::PositiveNumber);

  AvrSimOptions cycles_options;
  CLI::App* cycles = app.add_subcommand(
      "cycles", "measure the firmware's CPU cycles per command-and-sample and per HEARTBEAT, and its highest command rate");
  cycles->add_option("--elf", cycles_options.elf_path, "firmware ELF")->required();

  CLI11_PARSE(app, argc, argv);
  options.accel_present = !no_accel;

  try {
    if (*bench) return run_bench(bench_options, bench_seconds);
    if (*cycles) {
      std::cout << gaitlab::sim::measure_firmware_cycles(cycles_options).dump() << '\n' << std::flush;
      return 0;
    }
    if (options.elf_path.empty() || pty_path.empty()) {
      std::cerr << "gaitlab-avr-sim: --elf FILE and --pty PATH are required (see --help)\n";
      return 2;
    }
    return run_pty(options, pty_path, !fast);
  } catch (const std::runtime_error& e) {
    std::cerr << "gaitlab-avr-sim: " << e.what() << '\n';
    return 2;
  }
}
