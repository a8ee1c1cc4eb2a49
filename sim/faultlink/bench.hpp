#pragma once
// `gaitlab-faultlink bench`: what each fault costs a training run. hostd trains the emulated Mega
// (gaitlab-emu, lockstep) for a fixed number of steps through this program's relay, once over a
// clean link and once per fault; one JSON object on stdout gives each run's steps/s, what the link
// saw (retransmitted commands, handshakes, bytes hit) and its slow-down against the clean run.
#include <cstdint>

namespace gaitlab::faultlink {

struct BenchOptions {
  int64_t steps = 400;       // per run, except the delay run
  int64_t delay_steps = 40;  // every step of the delay run waits a full round trip
  uint64_t seed = 1;
  double rate = 0.01;        // per-byte probability of the drop, flip and dup runs
  double delay_ms = 400.0;   // one-way, both ways
  double max_run_s = 300.0;  // a run still going after this is stopped and reported as unfinished
};

// Returns the process exit code: 0 when every run finished (a failed run is reported in the
// JSON with its exit code and the end of its stderr, and makes the code 1). Throws
// std::invalid_argument for a bad option, std::runtime_error when a program cannot be started.
int run_bench(const BenchOptions& options);

}  // namespace gaitlab::faultlink
