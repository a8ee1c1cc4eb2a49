#pragma once
// Q-learning with a CMAC (seed 000: "the Q-learning algorithm is used as the learning method and
// CMAC serves as the generalization method"), in one place: the tile coder, the per-action CMAC
// that generalises Q over the state, the running-maximum state scaling the seed describes, and
// the agent with its epsilon schedule.
//
// Tile coding as in Sutton's tiles3 (SPEC.md §6): m tilings of a uniform grid over [-1, 1]^n, tiling
// t shifted by t * (1, 3, 5, ...) / m of a tile, dense (every tile has its own weight; the states
// here have 1-3 dimensions), each update spread over the m active tiles with step alpha / m.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/env/env.hpp"
#include "host/learn/rng.hpp"

namespace gaitlab::host {

class TileCoder {
 public:
  // dims >= 1, tilings >= 1, resolution >= 1 tiles per dimension across [-1, 1]; throws
  // std::invalid_argument naming the bad one, or when the table would pass 2^24 tiles.
  TileCoder(int dims, int tilings, int resolution);
  // The active tile of every tiling for state s (components clamped to [-1, 1]), in tiling order.
  void active(const std::vector<double>& s, std::vector<int>& out) const;
  int dims() const { return dims_; }
  int tilings() const { return tilings_; }
  int resolution() const { return resolution_; }
  int size() const { return tilings_ * per_tiling_; }  // weights a CMAC over this coder holds

 private:
  int dims_, tilings_, resolution_;
  int per_tiling_;  // (resolution + 1)^dims: the offsets need one extra tile per dimension
};

// A function of the state, the sum of one weight per tiling.
class Cmac {
 public:
  explicit Cmac(const TileCoder& coder) : coder_(coder), w_(static_cast<size_t>(coder.size()), 0.0) {}
  double value(const std::vector<double>& s) const;
  // Moves value(s) towards target by alpha times the error (alpha in (0, 1]).
  void train(const std::vector<double>& s, double target, double alpha);
  // The same on tiles already found (TileCoder::active), for callers that ask several CMACs
  // over one coder about one state.
  double value_at(const std::vector<int>& tiles) const;
  void train_at(const std::vector<int>& tiles, double target, double alpha);
  const std::vector<double>& weights() const { return w_; }
  std::vector<double>& weights() { return w_; }

 private:
  TileCoder coder_;
  std::vector<double> w_;
  mutable std::vector<int> active_;
};

// The seed's state scaling: each component divided by the largest magnitude seen so far, which
// starts at `initial` (0.1 in the seed) and grows whenever a larger value arrives.
class RunningMaxScaler {
 public:
  RunningMaxScaler(int dims, double initial);
  std::vector<double> scale(const std::vector<double>& x);  // updates the maxima, then scales into [-1, 1]
  std::vector<double> scaled(const std::vector<double>& x) const;  // the same without updating (clamped)
  const std::vector<double>& maxima() const { return max_; }
  nlohmann::json to_json() const { return max_; }
  void restore(const nlohmann::json& j);

 private:
  std::vector<double> max_;
};

struct CmacQConfig {
  std::vector<double> actions;  // the parameter's grid (e.g. sway amounts in m): one Q per value
  double alpha = 0.2;           // the seed's "update rate"
  double gamma = 0.8;           // the seed's "learning rate": Q-learning's discount
  double epsilon = 0.2;         // initial exploration
  double epsilon_decay = 0.5;   // epsilon *= this after each successful trial...
  double epsilon_floor = 0.01;  // ...and becomes 0 once below this ("converges to 0 as it succeeds")
  int tilings = 8;
  int resolution = 8;           // tiles per state dimension across [-1, 1]
  // train_cmac_trials only: explore a whole trial at a time (with probability epsilon a trial
  // holds one random action throughout, otherwise every step is greedy) instead of each step.
  // A trial of 20 steps survives per-step exploration only when every random pick happens to
  // work, so epsilon, which decays on successes, would hardly ever decay.
  bool explore_per_trial = false;
};

// The seed's Tables 5-7 ("seed000"): update rate alpha 0.2; learning rate (Q-learning's gamma)
// 0.8 stepping in place and for 20 cm steps, 0.7 for 15 cm; initial epsilon 0.2 in place, 0.1
// forward. Coarse tiles (resolution 2) and per-trial exploration are ours: the seed leaves them open.
CmacQConfig cmac_q_preset(const std::string& name, const std::string& task, double step_length_m);
// Reads {"alpha": .., ...} over `base`; throws ConfigError naming "cmac-q.<key>" and the value. The
// action grid is the task's, not a key.
CmacQConfig cmac_q_config_from_json(const nlohmann::json& j, CmacQConfig base);
nlohmann::json to_json(const CmacQConfig& c);

class CmacQ {
 public:
  // Throws std::invalid_argument naming the bad field (an empty action grid, alpha outside (0, 1],
  // gamma outside [0, 1], epsilon outside [0, 1], ...).
  CmacQ(const CmacQConfig& config, int state_dims);

  // Epsilon-greedy; ties between equal Q values go to the lowest action index.
  int act(const std::vector<double>& s, Rng& rng) const;
  int greedy(const std::vector<double>& s) const;
  double q(const std::vector<double>& s, int action) const;
  // One Q-learning backup: Q(s, a) += alpha (r + gamma max_a' Q(s', a') - Q(s, a)); without the
  // max term when the transition ended the trial.
  void update(const std::vector<double>& s, int action, double reward, const std::vector<double>& next, bool terminal);
  // The epsilon schedule: a success decays it, a failure leaves it.
  void end_trial(bool success);

  double epsilon() const { return epsilon_; }
  double action_value(int action) const { return config_.actions.at(static_cast<size_t>(action)); }
  int action_count() const { return static_cast<int>(config_.actions.size()); }
  const CmacQConfig& config() const { return config_; }
  int state_dims() const { return coder_.dims(); }

  nlohmann::json checkpoint() const;
  void restore(const nlohmann::json& state);  // same config and state_dims as the agent that saved it

 private:
  int greedy_at(const std::vector<int>& tiles) const;

  CmacQConfig config_;
  TileCoder coder_;
  std::vector<Cmac> q_;  // one per action, all over coder_
  double epsilon_;
  mutable std::vector<int> tiles_, next_tiles_;  // scratch
};

// One plane's agent as seed 000 runs it, trial by trial: a CmacQ deciding once per step on the
// state scaled by running maxima from 0.1 (RunningMaxScaler), learning from each step's reward.
// With config.explore_per_trial, begin_trial decides (with probability epsilon) that the whole
// trial holds one random action; otherwise every step is epsilon-greedy.
class CmacPlaneAgent {
 public:
  CmacPlaneAgent(const CmacQConfig& config, int state_dims);
  void begin_trial(Rng& rng);
  // The action for `state` (raw, unscaled); remembered for learn().
  int decide(const std::vector<double>& state, Rng& rng);
  // The Q-learning backup of the last decision, given what followed it.
  void learn(double reward, const std::vector<double>& next_state, bool terminal);
  // Greedy, without learning, scaling or remembering: evaluation.
  int greedy(const std::vector<double>& state) const;
  void end_trial(bool success) { agent_.end_trial(success); }

  bool explored() const { return held_ >= 0; }  // this trial holds a random action
  const CmacQ& q() const { return agent_; }
  double epsilon() const { return agent_.epsilon(); }
  nlohmann::json checkpoint() const;
  void restore(const nlohmann::json& state);

 private:
  CmacQ agent_;
  RunningMaxScaler scaler_;
  int held_ = -1;
  int last_action_ = -1;
  std::vector<double> last_state_;  // scaled
};

// Seed 000's "converged": every agent's epsilon has reached 0 and the `confirm` trials after that
// all succeeded (greedy, still learning). A failure after epsilon reached 0 restarts the count
// from that trial.
class ConvergenceTracker {
 public:
  explicit ConvergenceTracker(int confirm) : confirm_(confirm) {}
  // After each trial; returns converged().
  bool record(int trial, bool success, bool epsilon_zero);
  bool converged() const { return zero_at_ > 0 && confirmed_ >= confirm_; }
  int converged_at() const { return converged() ? zero_at_ : 0; }  // the trial epsilon reached 0 for good
  nlohmann::json to_json() const { return {{"zero_at", zero_at_}, {"confirmed", confirmed_}}; }
  void restore(const nlohmann::json& j);

 private:
  int confirm_;
  int zero_at_ = 0, confirmed_ = 0;
};

// Trial-by-trial training of one CmacPlaneAgent on a discrete `env` whose action i means
// config.actions[i]; a trial succeeds when it ends by truncation (it ran its course) rather than
// by termination (a failure). Stops when converged (ConvergenceTracker) or after max_trials.
struct CmacTrials {
  int trials = 0;              // trials run
  int converged_at = 0;        // ConvergenceTracker::converged_at; 0 if not converged
  bool converged = false;
  double greedy_action = 0.0;  // the parameter the greedy policy picks at the end, from the last trial's first state
  std::vector<char> success;   // per trial
};
CmacTrials train_cmac_trials(Env& env, const CmacQConfig& config, uint64_t seed, int max_trials, int confirm);

}  // namespace gaitlab::host
