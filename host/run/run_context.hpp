#pragma once
// The TrainContext a learner's loop runs inside: budget, Ctrl-C, log.jsonl, checkpoints, policy, and
// the progress display (a bar on a terminal, plain lines when piped).
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>

#include "host/learn/learner.hpp"
#include "host/run/run_dir.hpp"

namespace gaitlab::host {

struct Budget {
  int64_t steps = 0;        // 0 = no limit
  int64_t episodes = 0;     // 0 = no limit
  int64_t generations = 0;  // population learners' generations / iterations; 0 = no limit
  double minutes = 0;       // 0 = no limit
};

// How much of the budget a run has spent, 0 to 1: the largest share of any limit that is set (the
// first one spent stops the run), 0 when none is.
double budget_spent(const Budget& budget, int64_t total_steps, int64_t episodes, int64_t generations,
                    double wall_s);

// The terminal's one redrawn line: a 30-column bar over budget_spent, the episode (or the generation
// of a population learner), steps, return and reward window.
std::string progress_bar(const Budget& budget, const EpisodeStats& stats, double wall_s);

// Seconds on a monotonic clock. RunContext reads time only through one, so tests can drive it.
using SecondsClock = std::function<double()>;
double steady_seconds();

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
  RunContext(RunDir& run, const Budget& budget, FILE* progress_out, SecondsClock clock = steady_seconds);
  bool should_stop(int64_t total_steps, int64_t episodes) const override;
  bool should_stop(int64_t total_steps, int64_t episodes, int64_t generations) const override;
  void on_episode(const EpisodeStats& stats) override;
  void stopped_early(const char* reason) override { stop_reason_ = reason; }
  void save_checkpoint(const nlohmann::json& state) override;
  void save_policy(const nlohmann::json& policy) override;
  // Both files as a pair; the checkpoint records how many lines of log.jsonl it covers
  // ("log_lines"), so a resume can drop the lines of episodes it does not hold.
  void save(const nlohmann::json& state, const nlohmann::json& policy) override;

  // Why the loop stopped, for the final message: "steps", "episodes", "generations", "minutes",
  // "interrupted", or what the loop gave stopped_early ("converged").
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
  SecondsClock clock_;
  double start_s_;
  int64_t steps_before_ = 0;  // total_steps when this process started: a resume's are not its own
  mutable const char* stop_reason_ = "";
  int64_t episodes_logged_ = 0;
  EpisodeStats first_;
  EpisodeStats last_;
};

}  // namespace gaitlab::host
