#pragma once
// What a learner's training loop reports to, and asks of, the run that hosts it (host/run/). The
// loop itself lives in the learner's own file, CleanRL style.
#include <algorithm>
#include <cstdint>
#include <exception>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace gaitlab::host {

struct EpisodeStats {
  int64_t episode = 0;         // index, from 0
  double episode_return = 0.0;
  int64_t steps = 0;           // steps in this episode
  int64_t total_steps = 0;     // steps since the start of the run (resumes included)
  int64_t total_episodes = 0;  // episodes since the start of the run (resumes included): what --episodes counts
  int64_t generations = 0;     // population learners' generations / iterations so far (resumes included); else 0
  double reward_window = 0.0;  // mean of the last `window` rewards (seed 002: 1000)
  int64_t falls = 0;           // steps in this episode with tilt beyond the threshold
  int64_t rollouts = 1;        // episodes this record covers: 1, or a population learner's whole generation
  nlohmann::json extra;        // learner-specific metrics under CleanRL's prefixes, e.g. {"losses/td_loss": 0.01}
};

// The reward a learner trains on: clipped to [-clip, clip], or untouched when clip is 0. On the walker
// a fall's -100 is a thousand times a good step's reward; unclipped it swamps every other signal.
inline double clip_reward(double reward, double clip) {
  return clip > 0.0 ? std::clamp(reward, -clip, clip) : reward;
}

class TrainContext {
 public:
  virtual ~TrainContext() = default;
  // True once the budget is spent or the user pressed Ctrl-C; the loop then checkpoints and returns.
  virtual bool should_stop(int64_t total_steps, int64_t episodes) const = 0;
  // Population learners (NEAT, ARS) also count generations / iterations; the default ignores them.
  virtual bool should_stop(int64_t total_steps, int64_t episodes, int64_t generations) const {
    (void)generations;
    return should_stop(total_steps, episodes);
  }
  // A loop that ends on its own before any budget (cmac-q, once converged) says why, for the
  // run's final message.
  virtual void stopped_early(const char* reason) { (void)reason; }
  // One line of log.jsonl, and the progress display.
  virtual void on_episode(const EpisodeStats& stats) = 0;
  // Atomically replaces the run's checkpoint with `state` (write-then-rename).
  virtual void save_checkpoint(const nlohmann::json& state) = 0;
  // The greedy policy, for policy.json and `hostd eval`.
  virtual void save_policy(const nlohmann::json& policy) = 0;
  // A checkpoint and the policy of the same state, as a pair: a run that ends at any moment leaves a
  // policy.json that is the checkpoint's. A run directory writes both before it renames either.
  virtual void save(const nlohmann::json& state, const nlohmann::json& policy) {
    save_checkpoint(state);
    save_policy(policy);
  }
};

// Runs a learner's training loop, then `save_final` (the checkpoint and policy of where it stopped),
// however the loop ends: the budget, Ctrl-C, or an exception — a link error, an allocation failure —
// which is rethrown after the save. A failed run so loses at most the episode in flight, and `hostd
// eval` has its policy. Call it after restoring a resumed state: a checkpoint the learner refuses
// must not be overwritten with a fresh agent's.
template <typename Loop, typename Save>
void train_then_save(Loop&& loop, Save&& save_final) {
  try {
    loop();
  } catch (...) {
    const std::exception_ptr failure = std::current_exception();
    try {
      save_final();
    } catch (const std::exception& save_error) {
      std::string why = "unknown error";
      try {
        std::rethrow_exception(failure);
      } catch (const std::exception& e) {
        why = e.what();
      } catch (...) {
      }
      throw std::runtime_error(why + "; and the final checkpoint could not be saved: " + save_error.what());
    }
    std::rethrow_exception(failure);
  }
  save_final();
}

}  // namespace gaitlab::host
