// DQN in one file, CleanRL order: presets and config parsing, the agent (network, acting, update,
// checkpoint), then the training loop top to bottom.
#include "host/learn/dqn.hpp"

#include "host/config/config_fields.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "host/learn/losses.hpp"

namespace gaitlab::host {

// ---------------------------------------------------------------------------------------------
// Config
// ---------------------------------------------------------------------------------------------

DqnConfig dqn_preset(const std::string& name) {
  if (name == "seed002") {
    // The struct defaults are this preset. The paper gives the network, Adam, Smooth L1, softmax(Q*T)
    // with T = 700 and the 1000-reward window; lr, gamma, batch, buffer and learning start are ours,
    // in the spirit of the small PyTorch tutorial DQNs it resembles (no separate target network).
    return DqnConfig{};
  }
  if (name == "modern") {
    // SB3 / CleanRL-style defaults (SPEC section 6): epsilon-greedy 1 -> 0.05, buffer 1e5, target
    // update 500, Huber loss, gradient-norm clip 10 (SB3). The seed-002 network is kept.
    DqnConfig c;
    c.exploration = "epsilon_greedy";
    c.learning_rate = 2.5e-4;
    c.gamma = 0.99;
    c.epsilon_start = 1.0;
    c.epsilon_end = 0.05;
    c.epsilon_decay_steps = 10000;
    c.batch_size = 128;
    c.buffer_size = 100000;
    c.learning_starts = 1000;
    c.train_every = 4;
    c.target_update_every = 500;
    c.tau = 1.0;
    c.max_grad_norm = 10.0;
    return c;
  }
  if (name == "walker") {
    // The modern preset sized for the walker's 24 observations and 81 grid actions: a wider
    // network, a longer exploration decay and a later start, as walker episodes run to 1 600 steps.
    DqnConfig c = dqn_preset("modern");
    c.hidden = {128, 128};
    c.epsilon_decay_steps = 50000;
    c.learning_starts = 5000;
    c.target_update_every = 1000;
    return c;
  }
  if (name == "pushes") {
    // The pushed Mega (hostd --pushes; with the task settings of mega_balance_preset): leaning
    // against a push takes several like hip moves in a row before the tilt answers, and the seed's
    // near-greedy softmax with one-step targets rarely found that (README "Figures"). Exploration
    // holds a random move for up to 10 steps, the targets sum 5 rewards, and a Polyak-averaged
    // target network with a wider net and a smaller step keeps the noisy pushed returns from
    // throwing the policy about.
    DqnConfig c;
    c.hidden = {64, 64};
    c.learning_rate = 5e-4;
    c.exploration = "epsilon_greedy";
    c.epsilon_start = 1.0;
    c.epsilon_end = 0.05;
    c.epsilon_decay_steps = 10000;
    c.epsilon_repeat_max = 10;
    c.target_update_every = 1;
    c.tau = 0.01;
    c.n_step = 5;
    return c;
  }
  throw ConfigError("dqn.preset: \"" + name + "\" is not a known preset (known: seed002, modern, walker, pushes)");
}

namespace {

const ConfigFields<DqnConfig>& dqn_fields() {
  using namespace config_range;
  static const ConfigFields<DqnConfig> fields =
      ConfigFields<DqnConfig>("dqn")
          .layer_widths("hidden", &DqnConfig::hidden)
          .number("learning_rate", &DqnConfig::learning_rate, positive, "is not > 0")
          .number("adam_beta1", &DqnConfig::adam_beta1, unit_open_right, "is not in [0, 1)")
          .number("adam_beta2", &DqnConfig::adam_beta2, unit_open_right, "is not in [0, 1)")
          .number("adam_eps", &DqnConfig::adam_eps, positive, "is not > 0")
          .number("gamma", &DqnConfig::gamma, unit_closed, "is not in [0, 1]")
          .choice("exploration", &DqnConfig::exploration, {"softmax", "epsilon_greedy"})
          .number("temperature", &DqnConfig::temperature, positive, "is not > 0")
          .number("epsilon_start", &DqnConfig::epsilon_start, unit_closed, "is not in [0, 1]")
          .number("epsilon_end", &DqnConfig::epsilon_end, unit_closed, "is not in [0, 1]")
          .integer("epsilon_decay_steps", &DqnConfig::epsilon_decay_steps, 0)
          .integer("epsilon_repeat_max", &DqnConfig::epsilon_repeat_max, 1, 1000)
          .integer("batch_size", &DqnConfig::batch_size, 1, config_limit::kMaxBatchSize)
          .integer("buffer_size", &DqnConfig::buffer_size, 1, config_limit::kMaxBufferSize)
          .integer("learning_starts", &DqnConfig::learning_starts, 0)
          .integer("train_every", &DqnConfig::train_every, 1)
          .integer("target_update_every", &DqnConfig::target_update_every, 1)
          .number("tau", &DqnConfig::tau, unit_open_left, "is not in (0, 1]")
          .integer("n_step", &DqnConfig::n_step, 1, 100)
          .number("huber_delta", &DqnConfig::huber_delta, positive, "is not > 0")
          .number("max_grad_norm", &DqnConfig::max_grad_norm, non_negative, "is not >= 0")
          .integer("reward_window", &DqnConfig::reward_window, 1, config_limit::kMaxRewardWindow)
          .integer("checkpoint_every_episodes", &DqnConfig::checkpoint_every_episodes, 1);
  return fields;
}

}  // namespace

DqnConfig dqn_config_from_json(const nlohmann::json& j, DqnConfig base) { return dqn_fields().apply(j, base); }

nlohmann::json to_json(const DqnConfig& c) { return dqn_fields().to_json(c); }

// ---------------------------------------------------------------------------------------------
// The agent
// ---------------------------------------------------------------------------------------------

namespace {

std::vector<int> layer_sizes(const DqnConfig& c, int obs_dim, int action_count) {
  std::vector<int> sizes{obs_dim};
  sizes.insert(sizes.end(), c.hidden.begin(), c.hidden.end());
  sizes.push_back(action_count);
  return sizes;
}

int argmax_column(const Eigen::MatrixXf& q, Eigen::Index col) {
  Eigen::Index best = 0;
  for (Eigen::Index a = 1; a < q.rows(); ++a) {
    if (q(a, col) > q(best, col)) best = a;
  }
  return static_cast<int>(best);
}

}  // namespace

Dqn::Dqn(const DqnConfig& config, int obs_dim, int action_count, uint64_t seed)
    : config_(config), obs_dim_(obs_dim), action_count_(action_count), rng_(make_rng(seed, 2)) {
  if (obs_dim <= 0 || action_count <= 0) {
    throw ConfigError("dqn: obs_dim " + std::to_string(obs_dim) + " and action_count " +
                      std::to_string(action_count) + " must be > 0");
  }
  online_ = Mlp(layer_sizes(config_, obs_dim, action_count), rng_);
  target_ = online_;
  grad_ = Eigen::VectorXf::Zero(online_.param_count());
  adam_ = Adam({ParamBlock{online_.params().data(), grad_.data(), online_.param_count()}},
               AdamConfig{static_cast<float>(config_.learning_rate), static_cast<float>(config_.adam_beta1),
                          static_cast<float>(config_.adam_beta2), static_cast<float>(config_.adam_eps)});
  replay_ = ReplayBuffer(config_.buffer_size, obs_dim);
  batch_ = ReplayBatch(obs_dim, config_.batch_size);
  grad_out_ = Eigen::MatrixXf::Zero(action_count, config_.batch_size);
  td_diff_ = Eigen::VectorXf::Zero(config_.batch_size);
  td_grad_ = Eigen::VectorXf::Zero(config_.batch_size);
  act_input_ = Eigen::MatrixXf::Zero(obs_dim, 1);
  probs_.resize(static_cast<size_t>(action_count));
}

const Eigen::MatrixXf& Dqn::q_of(const std::vector<float>& obs) const {
  if (static_cast<int>(obs.size()) != obs_dim_) {
    throw ConfigError("dqn: observation has " + std::to_string(obs.size()) + " values, expected " +
                      std::to_string(obs_dim_));
  }
  act_input_.col(0) = Eigen::Map<const Eigen::VectorXf>(obs.data(), obs_dim_);
  return online_.forward(act_input_, act_ws_);
}

std::vector<float> Dqn::q_values(const std::vector<float>& obs) const {
  const Eigen::MatrixXf& q = q_of(obs);
  return {q.data(), q.data() + q.size()};
}

int Dqn::act_greedy(const std::vector<float>& obs) const { return argmax_column(q_of(obs), 0); }

double Dqn::epsilon() const {
  if (config_.epsilon_decay_steps <= 0) return config_.epsilon_end;
  const double frac = std::min(1.0, static_cast<double>(steps_) / config_.epsilon_decay_steps);
  return config_.epsilon_start + frac * (config_.epsilon_end - config_.epsilon_start);
}

int Dqn::act(const std::vector<float>& obs) {
  const Eigen::MatrixXf& q = q_of(obs);
  if (config_.exploration == "epsilon_greedy") {
    if (hold_left_ > 0) {
      --hold_left_;
      return held_action_;
    }
    if (uniform01(rng_) < epsilon()) {
      held_action_ = static_cast<int>(uniform_index(rng_, action_count_));
      hold_left_ = draw_hold_steps() - 1;
      return held_action_;
    }
    return argmax_column(q, 0);
  }
  // softmax(Q*T): subtracting max Q first keeps exp() finite at T in the thousands.
  const int best = argmax_column(q, 0);
  double total = 0.0;
  for (int a = 0; a < action_count_; ++a) {
    probs_[static_cast<size_t>(a)] = std::exp(config_.temperature * (static_cast<double>(q(a, 0)) - q(best, 0)));
    total += probs_[static_cast<size_t>(a)];
  }
  double u = uniform01(rng_) * total;
  for (int a = 0; a < action_count_; ++a) {
    u -= probs_[static_cast<size_t>(a)];
    if (u < 0.0) return a;
  }
  return best;  // u landed on the rounding residue
}

int Dqn::draw_hold_steps() {
  if (config_.epsilon_repeat_max <= 1) return 1;
  double total = 0.0;
  for (int n = 1; n <= config_.epsilon_repeat_max; ++n) total += 1.0 / (static_cast<double>(n) * n);
  double u = uniform01(rng_) * total;
  for (int n = 1; n < config_.epsilon_repeat_max; ++n) {
    u -= 1.0 / (static_cast<double>(n) * n);
    if (u < 0.0) return n;
  }
  return config_.epsilon_repeat_max;
}

float Dqn::update_once() {
  replay_.sample(rng_, batch_);
  const auto gamma = static_cast<float>(std::pow(config_.gamma, config_.n_step));
  const Eigen::Index n = batch_.size();

  // TD target from the target network: r + gamma^n * max_a' Q_target(s', a') unless terminated.
  const Eigen::MatrixXf& q_next = target_.forward(batch_.next_obs, target_ws_);
  for (Eigen::Index b = 0; b < n; ++b) {
    td_diff_(b) = -(batch_.rewards(b) + gamma * (1.0f - batch_.dones(b)) * q_next.col(b).maxCoeff());
  }

  const Eigen::MatrixXf& q = online_.forward(batch_.obs, online_ws_);
  for (Eigen::Index b = 0; b < n; ++b) td_diff_(b) += q(batch_.actions(b), b);
  const float loss = smooth_l1(td_diff_, static_cast<float>(config_.huber_delta), td_grad_);

  // Only the taken action's Q gets a gradient.
  grad_out_.setZero();
  for (Eigen::Index b = 0; b < n; ++b) grad_out_(batch_.actions(b), b) = td_grad_(b);
  online_.backward(grad_out_, online_ws_, grad_.data());

  if (config_.max_grad_norm > 0.0) {
    const float norm = grad_.norm();
    if (norm > config_.max_grad_norm) grad_ *= static_cast<float>(config_.max_grad_norm) / norm;
  }
  adam_.step();
  ++updates_;
  return loss;
}

void Dqn::sync_target() {
  if (config_.tau >= 1.0) {
    target_.params() = online_.params();
  } else {
    const auto tau = static_cast<float>(config_.tau);
    target_.params() = tau * online_.params() + (1.0f - tau) * target_.params();
  }
}

std::optional<float> Dqn::observe(const std::vector<float>& obs, int action, double reward,
                                  const std::vector<float>& next_obs, bool terminated, bool truncated) {
  if (action < 0 || action >= action_count_) {
    throw ConfigError("dqn: action " + std::to_string(action) + " is not in [0, " + std::to_string(action_count_) + ")");
  }
  if (config_.n_step == 1) {
    replay_.add(obs, action, static_cast<float>(reward), next_obs, terminated);
  } else {
    pending_.push_back({obs, action, reward});
    if (terminated) {
      while (!pending_.empty()) store_oldest_pending(next_obs, true);
    } else if (truncated) {
      pending_.clear();
    } else if (static_cast<int>(pending_.size()) == config_.n_step) {
      store_oldest_pending(next_obs, false);
    }
  }
  ++steps_;
  std::optional<float> loss;
  if (steps_ > config_.learning_starts) {
    if (steps_ % config_.train_every == 0) loss = update_once();
    if (steps_ % config_.target_update_every == 0) sync_target();
  }
  return loss;
}

void Dqn::store_oldest_pending(const std::vector<float>& next_obs, bool terminated) {
  double sum = 0.0;
  double discount = 1.0;
  for (const Pending& p : pending_) {
    sum += discount * p.reward;
    discount *= config_.gamma;
  }
  replay_.add(pending_.front().obs, pending_.front().action, static_cast<float>(sum), next_obs, terminated);
  pending_.erase(pending_.begin());
}

nlohmann::json Dqn::checkpoint() const {
  const auto count = static_cast<size_t>(online_.param_count());
  return {{"learner", "dqn"},
          {"config", to_json(config_)},
          {"obs_dim", obs_dim_},
          {"actions", action_count_},
          {"online", floats_to_base64(online_.params().data(), count)},
          {"target", floats_to_base64(target_.params().data(), count)},
          {"adam", adam_.state()},
          {"rng", rng_state(rng_)},
          {"steps", steps_},
          {"updates", updates_},
          {"held_action", held_action_},
          {"hold_left", hold_left_},
          {"replay", replay_.to_json()}};
}

void Dqn::restore(const nlohmann::json& state) {
  try {
    if (state.at("learner") != "dqn") throw ConfigError("checkpoint.learner: " + state.at("learner").dump() + " is not \"dqn\"");
    if (state.at("obs_dim").get<int>() != obs_dim_ || state.at("actions").get<int>() != action_count_) {
      throw ConfigError("checkpoint: obs_dim " + state.at("obs_dim").dump() + " / actions " + state.at("actions").dump() +
                        " do not match this run's " + std::to_string(obs_dim_) + " / " + std::to_string(action_count_));
    }
    const auto count = static_cast<size_t>(online_.param_count());
    base64_to_floats(state.at("online").get<std::string>(), online_.params().data(), count, "checkpoint.online");
    base64_to_floats(state.at("target").get<std::string>(), target_.params().data(), count, "checkpoint.target");
    adam_.restore(state.at("adam"));
    rng_restore(rng_, state.at("rng").get<std::string>());
    steps_ = state.at("steps").get<int64_t>();
    updates_ = state.at("updates").get<int64_t>();
    held_action_ = state.value("held_action", 0);
    hold_left_ = state.value("hold_left", 0);
    replay_.restore(state.at("replay"));
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(std::string("checkpoint: malformed dqn state: ") + e.what());
  }
}

nlohmann::json Dqn::policy() const {
  return {{"learner", "dqn"}, {"obs_dim", obs_dim_}, {"actions", action_count_}, {"network", online_.to_json()}};
}

int Dqn::policy_act(const nlohmann::json& policy, const std::vector<float>& obs) { return DqnPolicy(policy).act(obs); }

DqnPolicy::DqnPolicy(const nlohmann::json& policy) {
  if (!policy.is_object() || policy.value("learner", "") != "dqn" || !policy.contains("network")) {
    throw ConfigError("policy: not a dqn policy (expected {\"learner\":\"dqn\",\"network\":...})");
  }
  net_ = Mlp::from_json(policy.at("network"));
}

int DqnPolicy::act(const std::vector<float>& obs) const {
  if (static_cast<int>(obs.size()) != net_.input_size()) {
    throw ConfigError("policy: observation has " + std::to_string(obs.size()) + " values, the network takes " +
                      std::to_string(net_.input_size()));
  }
  const Eigen::Map<const Eigen::MatrixXf> x(obs.data(), net_.input_size(), 1);
  return argmax_column(net_.forward(x, ws_), 0);
}

// ---------------------------------------------------------------------------------------------
// The training loop
// ---------------------------------------------------------------------------------------------

void train_dqn(Env& env, const DqnConfig& config, uint64_t seed, TrainContext& ctx, const nlohmann::json* resume_from) {
  const EnvSpec& spec = env.spec();
  Dqn agent(config, spec.obs_dim, spec.action_count, seed);
  int64_t total_steps = 0;
  int64_t episodes = 0;
  // The reward window spans episodes (seed 002 plots it per epoch): a ring of the last N rewards.
  std::vector<double> window;
  size_t window_next = 0;

  auto state = [&] {
    std::vector<double> ordered;  // oldest first, so a restore can refill the ring in order
    for (size_t i = 0; i < window.size(); ++i) ordered.push_back(window[(window_next + i) % window.size()]);
    return nlohmann::json{{"learner", "dqn"},
                          {"agent", agent.checkpoint()},
                          {"loop", {{"total_steps", total_steps}, {"episodes", episodes}, {"reward_window", ordered}}}};
  };

  if (resume_from != nullptr) {
    try {
      agent.restore(resume_from->at("agent"));
      const auto& loop = resume_from->at("loop");
      total_steps = loop.at("total_steps").get<int64_t>();
      episodes = loop.at("episodes").get<int64_t>();
      window = loop.at("reward_window").get<std::vector<double>>();
      if (window.size() > static_cast<size_t>(config.reward_window)) {
        window.erase(window.begin(), window.end() - config.reward_window);
      }
      window_next = 0;
    } catch (const nlohmann::json::exception& e) {
      throw ConfigError(std::string("checkpoint: malformed training state: ") + e.what());
    }
  }

  train_then_save([&] {
    while (!ctx.should_stop(total_steps, episodes)) {
      std::vector<float> obs = env.reset();
      EpisodeStats stats;
      stats.episode = episodes;
      double loss_sum = 0.0;
      int64_t loss_count = 0;
      bool finished = false;

      while (!ctx.should_stop(total_steps, episodes)) {
        const int action = agent.act(obs);
        StepResult result = env.step(action);
        ++total_steps;
        ++stats.steps;
        stats.episode_return += result.reward;
        if (result.fell) ++stats.falls;
        if (window.size() < static_cast<size_t>(config.reward_window)) {
          window.push_back(result.reward);
        } else {
          window[window_next] = result.reward;
          window_next = (window_next + 1) % window.size();
        }

        if (const auto loss = agent.observe(obs, action, result.reward, result.obs, result.terminated, result.truncated)) {
          loss_sum += *loss;
          ++loss_count;
        }
        obs = std::move(result.obs);
        if (result.terminated || result.truncated) {
          finished = true;
          break;
        }
      }
      if (!finished) break;  // budget spent mid-episode

      ++episodes;
      stats.total_steps = total_steps;
      stats.total_episodes = episodes;
      double window_sum = 0.0;
      for (double r : window) window_sum += r;
      stats.reward_window = window.empty() ? 0.0 : window_sum / static_cast<double>(window.size());
      stats.extra = {{"updates", agent.updates()}};
      if (loss_count > 0) stats.extra["losses/td_loss"] = loss_sum / static_cast<double>(loss_count);
      if (config.exploration == "epsilon_greedy") stats.extra["charts/epsilon"] = agent.epsilon();
      ctx.on_episode(stats);
      if (episodes % config.checkpoint_every_episodes == 0) ctx.save(state(), agent.policy());
    }
  }, [&] { ctx.save(state(), agent.policy()); });
}

}  // namespace gaitlab::host
