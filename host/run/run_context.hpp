#pragma once
// The TrainContext a learner's loop runs inside: budget, Ctrl-C, log.jsonl, checkpoints, policy, and
// the progress display (a bar on a terminal, plain lines when piped).
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <stdexcept>

#include "host/learn/learner.hpp"
#include "host/run/run_dir.hpp"

namespace gaitlab::host {

struct Budget {
  int64_t steps = 0;        // 0 = no limit
  int64_t episodes = 0;     // 0 = no limit
  int64_t generations = 0;  // population learners' generations / iterations; 0 = no limit
  double minutes = 0;       // 0 = no limit
};

// Set by the SIGINT/SIGTERM handler; the loop notices it between steps, checkpoints and returns.
std::atomic<bool>& stop_requested();
void install_stop_handlers();
// Readable once a stop was requested (the handler writes to a pipe), for a wait that poll()s; -1
// before install_stop_handlers().
int stop_wake_fd();

// Ctrl-C arrived while nothing could be checkpointed yet (connecting to the robot): hostd exits 130.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RunContext : public TrainContext {
 public:
  RunContext(RunDir& run, const Budget& budget, FILE* progress_out);
  bool should_stop(int64_t total_steps, int64_t episodes) const override;
  bool should_stop(int64_t total_steps, int64_t episodes, int64_t generations) const override;
  void on_episode(const EpisodeStats& stats) override;
  void save_checkpoint(const nlohmann::json& state) override;
  void save_policy(const nlohmann::json& policy) override;
  // Both files as a pair; the checkpoint records how many lines of log.jsonl it covers
  // ("log_lines"), so a resume can drop the lines of episodes it does not hold.
  void save(const nlohmann::json& state, const nlohmann::json& policy) override;

  // Why the loop stopped, for the final message: "steps", "episodes", "generations", "minutes",
  // "interrupted".
  const char* stop_reason() const { return stop_reason_; }
  int64_t episodes_logged() const { return episodes_logged_; }
  const EpisodeStats& first() const { return first_; }
  const EpisodeStats& last() const { return last_; }

 private:
  double wall_s() const;

  RunDir& run_;
  Budget budget_;
  FILE* out_;
  bool tty_;
  std::chrono::steady_clock::time_point start_;
  mutable const char* stop_reason_ = "";
  int64_t episodes_logged_ = 0;
  EpisodeStats first_;
  EpisodeStats last_;
};

}  // namespace gaitlab::host
