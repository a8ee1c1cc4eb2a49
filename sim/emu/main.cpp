// gaitlab-emu: the emulated board on a pty, so hostd talks to it exactly as to /dev/ttyACM0.
//   gaitlab-emu --robot mega --pty PATH [--seed S] [--realtime] [--heartbeat-timeout-ms N]
//   gaitlab-emu bench --robot mega [--seconds S]
// Events go to stdout, one JSON object per line (emulator.hpp lists them).
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/frame.hpp"
#include "sim/emu/emulator.hpp"

namespace {

using gaitlab::sim::EmuOptions;
using gaitlab::sim::Emulator;
namespace proto = gaitlab::proto;

int g_signal_pipe[2] = {-1, -1};

void on_signal(int sig) {
  const unsigned char s = static_cast<unsigned char>(sig);
  // Only async-signal-safe calls here; the main loop does the rest.
  [[maybe_unused]] ssize_t n = write(g_signal_pipe[1], &s, 1);
}

void print_event(const nlohmann::json& event) {
  std::cout << event.dump() << '\n' << std::flush;
}

double wall_now_s() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

// Replaces a stale symlink; refuses to clobber anything else.
bool make_link(const std::string& target, const std::string& path) {
  struct stat st {};
  if (lstat(path.c_str(), &st) == 0) {
    if (!S_ISLNK(st.st_mode)) {
      std::cerr << "gaitlab-emu: refusing to overwrite '" << path << "': it exists and is not a symlink\n";
      return false;
    }
    if (unlink(path.c_str()) != 0) {
      std::cerr << "gaitlab-emu: cannot remove stale symlink '" << path << "': " << std::strerror(errno) << '\n';
      return false;
    }
  }
  if (symlink(target.c_str(), path.c_str()) != 0) {
    std::cerr << "gaitlab-emu: cannot create symlink '" << path << "' -> '" << target << "': " << std::strerror(errno) << '\n';
    return false;
  }
  return true;
}

int run_pty(const EmuOptions& options, const std::string& link_path) {
  Emulator emu(options);  // may throw invalid_argument before anything is created
  emu.set_event_sink(print_event);

  int master = -1;
  int slave = -1;
  char name[256] = {};
  if (openpty(&master, &slave, name, nullptr, nullptr) != 0) {
    std::cerr << "gaitlab-emu: openpty failed: " << std::strerror(errno) << '\n';
    return 1;
  }
  termios tio {};
  tcgetattr(slave, &tio);
  cfmakeraw(&tio);
  tcsetattr(slave, TCSANOW, &tio);
  // The slave stays open in this process for its whole life: the master then never sees EIO/HUP
  // when the host closes the port and opens it again.
  fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
  if (!make_link(name, link_path)) return 1;

  if (pipe(g_signal_pipe) != 0) return 1;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);

  print_event({{"event", "listening"}, {"pty", name}, {"path", link_path}, {"robot", options.robot},
               {"seed", options.seed}, {"sim_time_s", emu.sim_time_s()}});

  std::vector<uint8_t> pending;  // bytes the node sent that the pty did not take yet
  constexpr size_t kMaxPending = 64 * 1024;  // a port nobody reads loses old bytes, like a UART
  constexpr int kStaleBacklogBytes = 2048;    // ~5 s of heartbeats
  double last_s = wall_now_s();
  int exit_signal = 0;
  while (exit_signal == 0) {
    pollfd fds[2] = {{master, POLLIN, 0}, {g_signal_pipe[0], POLLIN, 0}};
    poll(fds, 2, 2);
    if (fds[1].revents & POLLIN) {
      unsigned char s = 0;
      if (read(g_signal_pipe[0], &s, 1) == 1) exit_signal = s;
    }
    if (fds[0].revents & POLLIN) {
      uint8_t buf[512];
      for (;;) {
        const ssize_t n = read(master, buf, sizeof buf);
        if (n <= 0) break;
        emu.receive_from_host(buf, static_cast<size_t>(n));
      }
    }
    const double now_s = wall_now_s();
    emu.advance(now_s - last_s);
    last_s = now_s;

    uint8_t out[512];
    for (size_t n; (n = emu.take_for_host(out, sizeof out)) > 0;) pending.insert(pending.end(), out, out + n);
    while (!pending.empty()) {
      const ssize_t n = write(master, pending.data(), pending.size());
      if (n <= 0) break;
      pending.erase(pending.begin(), pending.begin() + n);
    }
    if (pending.size() > kMaxPending) pending.erase(pending.begin(), pending.end() - kMaxPending);
    // Our own slave fd is never read, so with no host attached the node's bytes pile up in the
    // slave's input queue and a host opening the port would get seconds of stale frames. A host
    // that is attached drains the queue continuously; a backlog this deep means nobody is reading,
    // and a real board's USB bridge drops such bytes too.
    int queued = 0;
    if (ioctl(slave, FIONREAD, &queued) == 0 && queued > kStaleBacklogBytes) tcflush(slave, TCIFLUSH);
  }

  print_event({{"event", "exit"}, {"signal", exit_signal == SIGINT ? "SIGINT" : "SIGTERM"},
               {"sim_time_s", emu.sim_time_s()}});
  unlink(link_path.c_str());
  close(slave);
  close(master);
  return 0;
}

template <typename T>
void send_to(Emulator& emu, const T& msg, proto::FrameWriter& writer) {
  uint8_t buf[proto::kMaxWireFrame];
  const size_t n = writer.write(msg, buf, sizeof buf);
  emu.receive_from_host(buf, n);
}

int run_bench(const EmuOptions& options, double seconds) {
  Emulator emu(options);
  proto::FrameWriter writer;
  proto::Hello hello{proto::kProtocolVersion, proto::kSchemaHash, 1};
  send_to(emu, hello, writer);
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
    send_to(emu, cmd, writer);
    emu.advance(0.0);
    while (emu.take_for_host(sink, sizeof sink) > 0) {
    }
    proto::Heartbeat hb{};
    send_to(emu, hb, writer);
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
