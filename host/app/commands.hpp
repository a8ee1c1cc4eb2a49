#pragma once
// hostd's subcommands, one function each; main.cpp only parses the command line.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "host/app/connect.hpp"
#include "host/run/run_context.hpp"

namespace gaitlab::host {

constexpr const char* kHostdVersion = "0.1.0";
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;
constexpr int kExitInterrupted = 130;  // Ctrl-C before anything could be saved (while connecting)

// The run-defining flags are optional: unset, a new run takes the default and --resume the run's own;
// set, --resume refuses one that disagrees with the run.
struct TrainArgs {
  std::optional<std::string> robot;    // default: mega
  std::optional<std::string> task;     // default: mega-balance for the mega, brat-walk for the brat
  std::optional<std::string> learner;  // default: dqn
  ConnectOptions connect;
  bool emulate = false;
  Budget budget{};  // all zero: the learner's default_budget
  std::optional<uint64_t> seed;  // default: 1
  std::filesystem::path runs_root = "runs";
  std::optional<std::filesystem::path> config_file;
  std::optional<std::string> preset;
  std::optional<std::filesystem::path> resume;
  int threads = 1;  // population learners evaluate this many genomes / directions at once
  bool quiet = false;
  std::optional<std::filesystem::path> init_from;  // neat: start from this run's population
  bool ask_distance = false;  // brat-walk on a real robot: ask the operator for the distance walked
};

struct EvalArgs {
  std::filesystem::path policy;     // a learner's policy.json, or
  std::optional<std::string> baseline;  // a blind or scripted policy (host/learn/baselines.hpp)
  std::optional<std::string> task;  // default: the run's config.json, else mega-balance
  int threads = 1;                  // simulated tasks: episodes run in parallel
  std::optional<std::filesystem::path> truth_file;  // brat-walk over a port to the device rig: its --truth
  ConnectOptions connect;
  bool emulate = false;
  int episodes = 5;
  uint64_t seed = 1;
  std::optional<std::filesystem::path> config_file;
};

struct ProbeArgs {
  std::string port;
  uint32_t baud = kDefaultBaud;
  int timeout_ms = 3000;
  bool json = false;
  std::optional<std::string> secret_file;  // as ConnectOptions
  bool take_over = false;
};

struct BenchArgs {
  std::string name;
  double seconds = 3.0;
  int seeds = 20;         // neat-xor
  int threads = 1;        // neat-xor, ars-walker
  double minutes = 20.0;  // ars-walker: time budget
  uint64_t seed = 1;      // ars-walker
  std::optional<std::filesystem::path> config_file;  // ars-walker: {"ars": {...}} over the walker preset
  bool quiet = false;     // ars-walker: no progress lines
  std::optional<std::filesystem::path> peer_file;  // walker-steps: tools/bench-gymnasium-walker's JSON
  std::optional<std::filesystem::path> urdf;       // humanoid-steps: another robot's description
  std::string task = "hubo-step";                   // hubo-trials
  int max_trials = 100;                             // hubo-trials: per seed
  std::optional<double> step_length;                // hubo-trials: hubo-forward's step (m); default 0.15
};

struct CompareArgs {
  std::string task = "walker";
  std::vector<std::string> learners{"dqn", "neat", "ddpg", "ars"};
  int seeds = 5;                    // seeds 1..N per learner
  int64_t budget_steps = 200000;    // env steps per run (a population learner may finish its iteration)
  int eval_episodes = 20;           // held-out episodes judging each final policy
  std::optional<double> threshold;  // default: the task's solved return (walker: 300)
  int threads = 1;                  // runs trained side by side, one thread each
  std::filesystem::path runs_root = "runs";
  bool quiet = false;
};

// When no budget flag is given: dqn 3000 steps, neat and ars 20 generations, ddpg 50 000 steps.
Budget default_budget(const std::string& learner);

int run_train(const TrainArgs& args);
int run_eval(const EvalArgs& args);
int run_probe(const ProbeArgs& args);
int run_bench(const BenchArgs& args);
// compare.cpp: every learner x seed as a run under runs/compare__<task>__<time>/, then compare.md
// and compare.png there.
int run_compare(const CompareArgs& args);

}  // namespace gaitlab::host
