// gaitlab-faultlink: a faulty cable between a node and hostd, for tests and benches that need one.
//   gaitlab-faultlink --node PATH|tcp://HOST:PORT (--pty PATH | --listen tcp://ADDRESS:PORT)
//                     [--drop P] [--flip P] [--dup P] [--delay-ms D] [--delay-to-node-ms D]
//                     [--delay-to-host-ms D] [--at SPEC]... [--schedule FILE] [--seed S] [--trace FILE]
//   gaitlab-faultlink bench [--steps N] [--delay-steps N] [--seed S] [--delay-ms D] [--rate P] [--max-run-s S]
// Events go to stdout, one JSON object per line: listening, fault_start, fault_end, unplugged,
// replugged, client, counters (on SIGUSR1 and at exit), exit.
#include <signal.h>

#include <CLI/CLI.hpp>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/emu/pty_port.hpp"
#include "sim/faultlink/bench.hpp"
#include "sim/faultlink/relay.hpp"

namespace {

namespace fl = gaitlab::faultlink;

volatile sig_atomic_t g_counter_requests = 0;
void on_counters_request(int) { g_counter_requests = g_counter_requests + 1; }

void install_counters_request() {
  struct sigaction sa {};
  sa.sa_handler = on_counters_request;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // a write to stdout must not fail halfway
  sigaction(SIGUSR1, &sa, nullptr);
}

// A flag's fault from t = 0 for the whole run; its bad value is named with the flag.
void add_flag_fault(fl::FaultSchedule& schedule, const std::string& flag, fl::FaultKind kind, fl::Scope scope,
                    double value) {
  if (value == 0) return;  // NaN is not 0: it is refused below like any bad value
  fl::Fault f;
  f.kind = kind;
  f.scope = scope;
  f.value = value;
  try {
    schedule.add(f);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(flag + " " + std::to_string(value) + ": " + e.what());
  }
}

int run_relay(fl::RelayOptions options) {
  gaitlab::sim::SignalPipe signals;
  install_counters_request();
  fl::Relay relay(std::move(options), gaitlab::sim::print_event);
  try {
    relay.run(signals.fd(), &g_counter_requests);
  } catch (const std::runtime_error&) {
    gaitlab::sim::print_event(relay.counters_event());  // what it carried until the node went away
    throw;
  }
  const int sig = signals.take();
  gaitlab::sim::print_event(relay.counters_event());
  gaitlab::sim::print_event({{"event", "exit"}, {"signal", gaitlab::sim::SignalPipe::name(sig)}});
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gaitlab-faultlink: a fault-injecting relay between a node (pty or TCP) and hostd"};
  fl::RelayOptions options;
  double drop = 0, flip = 0, dup = 0, delay_ms = 0, delay_to_node_ms = 0, delay_to_host_ms = 0;
  std::vector<std::string> at_specs;
  std::string schedule_path;
  app.add_option("--node", options.node, "the node's end: a pty/tty path (gaitlab-emu --pty) or tcp://HOST:PORT");
  app.add_option("--pty", options.host_pty, "host side: symlink to create for a new pty (give hostd --port PATH)");
  app.add_option("--listen", options.listen, "host side: tcp://ADDRESS:PORT to listen on (PORT 0: any free port)");
  app.add_option("--drop", drop, "per-byte probability of losing a byte, both ways");
  app.add_option("--flip", flip, "per-byte probability of flipping one random bit, both ways");
  app.add_option("--dup", dup, "per-byte probability of sending a byte twice, both ways");
  app.add_option("--delay-ms", delay_ms, "one-way delay in ms, both ways (order kept)");
  app.add_option("--delay-to-node-ms", delay_to_node_ms, "one-way delay in ms, host -> node only");
  app.add_option("--delay-to-host-ms", delay_to_host_ms, "one-way delay in ms, node -> host only");
  app.add_option("--at", at_specs,
                 "a scheduled fault T:KIND[=VALUE][,for=D][,dir=to-node|to-host], T and D in seconds from the "
                 "start, KIND drop|flip|dup (probability), delay (ms), pause|unplug (for= only); repeatable, "
                 "e.g. --at 5:delay=400 --at 10:unplug,for=3");
  app.add_option("--schedule", schedule_path, "a file of --at specs, one per line ('#' starts a comment)");
  app.add_option("--seed", options.seed, "seed of the per-byte dice (each direction draws its own stream)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--trace", options.trace_path,
                 "write the JOINT_COMMANDs/HELLOs hostd sent and the SENSOR_SAMPLEs/CAPABILITIES the node sent, "
                 "as they left their sender, one JSON line each");

  fl::BenchOptions bench;
  CLI::App* bench_cmd = app.add_subcommand(
      "bench", "train the emulated Mega for a fixed number of steps through a clean relay and through each fault; "
               "print steps/s and the slow-down of each");
  bench_cmd->add_option("--steps", bench.steps, "training steps per run");
  bench_cmd->add_option("--seed", bench.seed, "seed of the emulator, the learner and the dice")
      ->check(CLI::NonNegativeNumber);
  bench_cmd->add_option("--rate", bench.rate, "per-byte probability of the drop, flip and dup runs");
  bench_cmd->add_option("--delay-ms", bench.delay_ms, "one-way delay of the delay run");
  bench_cmd->add_option("--max-run-s", bench.max_run_s, "stop a run still going after this many seconds");
  bench_cmd->add_option("--delay-steps", bench.delay_steps, "training steps of the delay run (each is a round trip)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11's own codes (105, 106...) mean nothing to a script; every bad command line is 2.
    return app.exit(e) == 0 ? 0 : 2;
  }

  try {
    if (*bench_cmd) return fl::run_bench(bench);
    add_flag_fault(options.schedule, "--drop", fl::FaultKind::Drop, fl::Scope::Both, drop);
    add_flag_fault(options.schedule, "--flip", fl::FaultKind::Flip, fl::Scope::Both, flip);
    add_flag_fault(options.schedule, "--dup", fl::FaultKind::Dup, fl::Scope::Both, dup);
    add_flag_fault(options.schedule, "--delay-ms", fl::FaultKind::Delay, fl::Scope::Both, delay_ms);
    // After --delay-ms: the one-direction delays start at the same instant and override it.
    add_flag_fault(options.schedule, "--delay-to-node-ms", fl::FaultKind::Delay, fl::Scope::ToNode, delay_to_node_ms);
    add_flag_fault(options.schedule, "--delay-to-host-ms", fl::FaultKind::Delay, fl::Scope::ToHost, delay_to_host_ms);
    std::vector<fl::Fault> scheduled;
    if (!schedule_path.empty()) scheduled = fl::read_schedule_file(schedule_path);
    for (const std::string& spec : at_specs) scheduled.push_back(fl::parse_fault_spec(spec));
    for (const fl::Fault& f : scheduled) options.schedule.add(f);
    return run_relay(std::move(options));
  } catch (const std::invalid_argument& e) {
    std::cerr << "gaitlab-faultlink: " << e.what() << '\n';
    return 2;
  } catch (const std::runtime_error& e) {
    std::cerr << "gaitlab-faultlink: " << e.what() << '\n';
    return 1;
  }
}
