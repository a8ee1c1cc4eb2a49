#include "host/learn/cmac_q.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "host/config/config_error.hpp"
#include "host/config/config_fields.hpp"

namespace gaitlab::host {
namespace {

void require(bool ok, const std::string& what, double value, const std::string& must) {
  if (!ok) throw std::invalid_argument(what + " " + std::to_string(value) + " " + must);
}

const ConfigFields<CmacQConfig>& cmac_q_fields() {
  using namespace config_range;
  static const ConfigFields<CmacQConfig> fields =
      ConfigFields<CmacQConfig>("cmac-q")
          .number("alpha", &CmacQConfig::alpha, unit_open_left, "is not in (0, 1]")
          .number("gamma", &CmacQConfig::gamma, unit_closed, "is not in [0, 1]")
          .number("epsilon", &CmacQConfig::epsilon, unit_closed, "is not in [0, 1]")
          .number("epsilon_decay", &CmacQConfig::epsilon_decay, unit_closed, "is not in [0, 1]")
          .number("epsilon_floor", &CmacQConfig::epsilon_floor, non_negative, "is not >= 0")
          .integer("tilings", &CmacQConfig::tilings, 1, 64)
          .integer("resolution", &CmacQConfig::resolution, 1, 64)
          .boolean("explore_per_trial", &CmacQConfig::explore_per_trial);
  return fields;
}

}  // namespace

CmacQConfig cmac_q_preset(const std::string& name, const std::string& task, double step_length_m) {
  if (name != "seed000") throw ConfigError("cmac-q.preset: \"" + name + "\" is not a known preset (known: seed000)");
  CmacQConfig c;
  c.alpha = 0.2;
  c.explore_per_trial = true;
  // The working choice hardly depends on the state: coarse tiles generalise it at once.
  c.resolution = 2;
  if (task == "hubo-step") {
    c.gamma = 0.8;  // Table 5
    c.epsilon = 0.2;
  } else {
    c.gamma = step_length_m < 0.175 ? 0.7 : 0.8;  // Table 6 (15 cm) or 7 (20 cm)
    c.epsilon = 0.1;
    // Coarser still: a first step that dooms the third must learn it from the backup, and that
    // reaches it only through tiles the steps share. At resolution 2 the first step's state has
    // tiles of its own: 15 cm took 22-23 trials on seeds 1-2, against 7 at resolution 1 (both
    // before the ankle servos' kd fix).
    c.resolution = 1;
  }
  return c;
}

CmacQConfig cmac_q_config_from_json(const nlohmann::json& j, CmacQConfig base) { return cmac_q_fields().apply(j, base); }

nlohmann::json to_json(const CmacQConfig& c) { return cmac_q_fields().to_json(c); }

TileCoder::TileCoder(int dims, int tilings, int resolution) : dims_(dims), tilings_(tilings), resolution_(resolution) {
  require(dims >= 1, "cmac: state dimensions", dims, "must be >= 1");
  require(tilings >= 1, "cmac: tilings", tilings, "must be >= 1");
  require(resolution >= 1, "cmac: resolution", resolution, "must be >= 1");
  double per = 1.0;
  for (int i = 0; i < dims; ++i) per *= resolution + 1;
  require(per * tilings <= double(1 << 24), "cmac: tilings x (resolution + 1)^dims =", per * tilings, "passes 2^24 tiles");
  per_tiling_ = static_cast<int>(per);
}

void TileCoder::active(const std::vector<double>& s, std::vector<int>& out) const {
  if (static_cast<int>(s.size()) != dims_) {
    throw std::invalid_argument("cmac: state has " + std::to_string(s.size()) + " components, not " + std::to_string(dims_));
  }
  out.resize(static_cast<size_t>(tilings_));
  for (int t = 0; t < tilings_; ++t) {
    int index = 0;
    for (int i = 0; i < dims_; ++i) {
      const double x = std::isfinite(s[static_cast<size_t>(i)]) ? std::clamp(s[static_cast<size_t>(i)], -1.0, 1.0) : 0.0;
      const double u = 0.5 * (x + 1.0) * resolution_;
      // Tiling t moves (2i + 1) t / m of a tile along dimension i: odd displacements keep the
      // tilings from lining up along any diagonal.
      const double offset = static_cast<double>((t * (2 * i + 1)) % tilings_) / tilings_;
      const int tile = std::min(resolution_, static_cast<int>(std::floor(u + offset)));
      index = index * (resolution_ + 1) + tile;
    }
    out[static_cast<size_t>(t)] = t * per_tiling_ + index;
  }
}

double Cmac::value_at(const std::vector<int>& tiles) const {
  double v = 0.0;
  for (int k : tiles) v += w_[static_cast<size_t>(k)];
  return v;
}

void Cmac::train_at(const std::vector<int>& tiles, double target, double alpha) {
  const double step = alpha * (target - value_at(tiles)) / static_cast<double>(tiles.size());
  for (int k : tiles) w_[static_cast<size_t>(k)] += step;
}

double Cmac::value(const std::vector<double>& s) const {
  coder_.active(s, active_);
  return value_at(active_);
}

void Cmac::train(const std::vector<double>& s, double target, double alpha) {
  coder_.active(s, active_);
  train_at(active_, target, alpha);
}

RunningMaxScaler::RunningMaxScaler(int dims, double initial) : max_(static_cast<size_t>(dims), initial) {
  require(initial > 0.0, "cmac: initial state maximum", initial, "must be > 0");
}

std::vector<double> RunningMaxScaler::scale(const std::vector<double>& x) {
  if (x.size() != max_.size()) {
    throw std::invalid_argument("cmac: state has " + std::to_string(x.size()) + " components, not " + std::to_string(max_.size()));
  }
  std::vector<double> out(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    if (std::isfinite(x[i])) max_[i] = std::max(max_[i], std::abs(x[i]));
    out[i] = std::isfinite(x[i]) ? x[i] / max_[i] : 0.0;
  }
  return out;
}

std::vector<double> RunningMaxScaler::scaled(const std::vector<double>& x) const {
  if (x.size() != max_.size()) {
    throw std::invalid_argument("cmac: state has " + std::to_string(x.size()) + " components, not " + std::to_string(max_.size()));
  }
  std::vector<double> out(x.size());
  for (size_t i = 0; i < x.size(); ++i) out[i] = std::isfinite(x[i]) ? std::clamp(x[i] / max_[i], -1.0, 1.0) : 0.0;
  return out;
}

void RunningMaxScaler::restore(const nlohmann::json& j) {
  const auto m = j.get<std::vector<double>>();
  if (m.size() != max_.size()) throw std::invalid_argument("cmac: saved state maxima have " + std::to_string(m.size()) + " values");
  max_ = m;
}

CmacQ::CmacQ(const CmacQConfig& config, int state_dims)
    : config_(config), coder_(state_dims, config.tilings, config.resolution), epsilon_(config.epsilon) {
  if (config_.actions.empty()) throw std::invalid_argument("cmac-q: actions is empty (give the parameter's grid)");
  require(config_.alpha > 0.0 && config_.alpha <= 1.0, "cmac-q: alpha", config_.alpha, "must be in (0, 1]");
  require(config_.gamma >= 0.0 && config_.gamma <= 1.0, "cmac-q: gamma", config_.gamma, "must be in [0, 1]");
  require(config_.epsilon >= 0.0 && config_.epsilon <= 1.0, "cmac-q: epsilon", config_.epsilon, "must be in [0, 1]");
  require(config_.epsilon_decay >= 0.0 && config_.epsilon_decay <= 1.0, "cmac-q: epsilon_decay", config_.epsilon_decay,
          "must be in [0, 1]");
  require(config_.epsilon_floor >= 0.0, "cmac-q: epsilon_floor", config_.epsilon_floor, "must be >= 0");
  q_.assign(config_.actions.size(), Cmac(coder_));
}

double CmacQ::q(const std::vector<double>& s, int action) const { return q_.at(static_cast<size_t>(action)).value(s); }

int CmacQ::greedy_at(const std::vector<int>& tiles) const {
  int best = 0;
  double best_q = q_[0].value_at(tiles);
  for (int a = 1; a < action_count(); ++a) {
    const double v = q_[static_cast<size_t>(a)].value_at(tiles);
    if (v > best_q) {
      best_q = v;
      best = a;
    }
  }
  return best;
}

int CmacQ::greedy(const std::vector<double>& s) const {
  coder_.active(s, tiles_);
  return greedy_at(tiles_);
}

int CmacQ::act(const std::vector<double>& s, Rng& rng) const {
  if (epsilon_ > 0.0 && uniform01(rng) < epsilon_) return static_cast<int>(uniform_index(rng, action_count()));
  return greedy(s);
}

void CmacQ::update(const std::vector<double>& s, int action, double reward, const std::vector<double>& next, bool terminal) {
  if (action < 0 || action >= action_count()) {
    throw std::invalid_argument("cmac-q: action " + std::to_string(action) + " is not in 0.." + std::to_string(action_count() - 1));
  }
  double target = reward;
  if (!terminal) {
    coder_.active(next, next_tiles_);
    target += config_.gamma * q_[static_cast<size_t>(greedy_at(next_tiles_))].value_at(next_tiles_);
  }
  coder_.active(s, tiles_);
  q_[static_cast<size_t>(action)].train_at(tiles_, target, config_.alpha);
}

void CmacQ::end_trial(bool success) {
  if (!success) return;
  epsilon_ *= config_.epsilon_decay;
  if (epsilon_ < config_.epsilon_floor) epsilon_ = 0.0;
}

nlohmann::json CmacQ::checkpoint() const {
  nlohmann::json weights = nlohmann::json::array();
  for (const Cmac& c : q_) weights.push_back(c.weights());
  return {{"learner", "cmac-q"}, {"state_dims", state_dims()}, {"actions", config_.actions}, {"epsilon", epsilon_},
          {"weights", weights}};
}

void CmacQ::restore(const nlohmann::json& state) {
  if (state.at("state_dims").get<int>() != state_dims() || state.at("actions").get<std::vector<double>>() != config_.actions) {
    throw std::invalid_argument("cmac-q: the checkpoint's state dimensions or action grid differ from this agent's");
  }
  const auto& weights = state.at("weights");
  if (weights.size() != q_.size()) throw std::invalid_argument("cmac-q: the checkpoint has " + std::to_string(weights.size()) + " Q tables");
  for (size_t a = 0; a < q_.size(); ++a) {
    auto w = weights[a].get<std::vector<double>>();
    if (w.size() != q_[a].weights().size()) throw std::invalid_argument("cmac-q: a saved Q table has the wrong size");
    q_[a].weights() = std::move(w);
  }
  epsilon_ = state.at("epsilon").get<double>();
}

CmacPlaneAgent::CmacPlaneAgent(const CmacQConfig& config, int state_dims)
    : agent_(config, state_dims), scaler_(state_dims, 0.1) {}

void CmacPlaneAgent::begin_trial(Rng& rng) {
  held_ = -1;
  last_action_ = -1;
  const CmacQConfig& c = agent_.config();
  if (c.explore_per_trial && agent_.epsilon() > 0.0 && uniform01(rng) < agent_.epsilon()) {
    held_ = static_cast<int>(uniform_index(rng, agent_.action_count()));
  }
}

int CmacPlaneAgent::decide(const std::vector<double>& state, Rng& rng) {
  last_state_ = scaler_.scale(state);
  if (agent_.config().explore_per_trial) {
    last_action_ = held_ >= 0 ? held_ : agent_.greedy(last_state_);
  } else {
    last_action_ = agent_.act(last_state_, rng);
  }
  return last_action_;
}

void CmacPlaneAgent::learn(double reward, const std::vector<double>& next_state, bool terminal) {
  if (last_action_ < 0) throw std::logic_error("cmac-q: learn() without a decision to learn from");
  agent_.update(last_state_, last_action_, reward, scaler_.scale(next_state), terminal);
}

int CmacPlaneAgent::greedy(const std::vector<double>& state) const {
  return agent_.greedy(scaler_.scaled(state));
}

nlohmann::json CmacPlaneAgent::checkpoint() const {
  nlohmann::json j = agent_.checkpoint();
  j["state_maxima"] = scaler_.to_json();
  return j;
}

void CmacPlaneAgent::restore(const nlohmann::json& state) {
  agent_.restore(state);
  scaler_.restore(state.at("state_maxima"));
}

bool ConvergenceTracker::record(int trial, bool success, bool epsilon_zero) {
  if (zero_at_ > 0) {
    confirmed_ = success ? confirmed_ + 1 : 0;
    if (!success) zero_at_ = epsilon_zero ? trial : 0;
  } else if (epsilon_zero) {
    zero_at_ = trial;
    confirmed_ = 0;
  }
  return converged();
}

void ConvergenceTracker::restore(const nlohmann::json& j) {
  zero_at_ = j.at("zero_at").get<int>();
  confirmed_ = j.at("confirmed").get<int>();
}

CmacTrials train_cmac_trials(Env& env, const CmacQConfig& config, uint64_t seed, int max_trials, int confirm) {
  const EnvSpec spec = env.spec();
  if (spec.action_count != static_cast<int>(config.actions.size())) {
    throw std::invalid_argument("cmac-q: " + spec.name + " has " + std::to_string(spec.action_count) + " actions, the grid " +
                                std::to_string(config.actions.size()));
  }
  CmacPlaneAgent agent(config, spec.obs_dim);
  ConvergenceTracker convergence(confirm);
  Rng rng = make_rng(seed);
  CmacTrials out;
  std::vector<double> first_state;
  auto to_double = [](const std::vector<float>& v) { return std::vector<double>(v.begin(), v.end()); };
  for (int trial = 1; trial <= max_trials; ++trial) {
    std::vector<double> s = to_double(env.reset());
    first_state = s;
    bool success = false;
    agent.begin_trial(rng);
    for (;;) {
      const StepResult r = env.step(agent.decide(s, rng));
      s = to_double(r.obs);
      agent.learn(r.reward, s, r.terminated);
      if (r.terminated) break;
      if (r.truncated) {
        success = true;
        break;
      }
    }
    agent.end_trial(success);
    out.trials = trial;
    out.success.push_back(success ? 1 : 0);
    if (convergence.record(trial, success, agent.epsilon() == 0.0)) break;
  }
  out.converged = convergence.converged();
  out.converged_at = convergence.converged_at();
  out.greedy_action = agent.q().action_value(agent.greedy(first_state));
  return out;
}

}  // namespace gaitlab::host
