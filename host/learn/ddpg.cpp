// DDPG in one file, CleanRL order: presets and config parsing, the agent (networks, acting, update,
// checkpoint), then the training loop.
#include "host/learn/ddpg.hpp"

#include <algorithm>
#include <cmath>

#include "host/config/config_fields.hpp"

namespace gaitlab::host {

// ---------------------------------------------------------------------------------------------
// Config
// ---------------------------------------------------------------------------------------------

DdpgConfig ddpg_preset(const std::string& name) {
  if (name == "cleanrl") return DdpgConfig{};  // CleanRL ddpg_continuous_action.py defaults
  if (name == "walker") {
    // Measured on this walker (README): the paper's 400-300 networks update about 100 times a second
    // on one core here and had not learned to walk after 100 000 steps; 128-128 networks update six
    // times faster and, with the fall's -100 clipped to -1 like ARS's rewards, learn to step forward
    // within 100 000 steps. Learning rates and gamma 0.98 as rl-zoo's DDPG on BipedalWalker.
    DdpgConfig c;
    c.actor_hidden = {128, 128};
    c.critic_hidden = {128, 128};
    c.actor_learning_rate = 1e-3;
    c.critic_learning_rate = 1e-3;
    c.gamma = 0.98;
    c.reward_clip = 1.0;
    c.buffer_size = 300000;
    c.learning_starts = 10000;
    c.batch_size = 128;
    c.noise_std = 0.1;
    return c;
  }
  throw ConfigError("ddpg.preset: \"" + name + "\" is not a known preset (known: cleanrl, walker)");
}

namespace {

const ConfigFields<DdpgConfig>& ddpg_fields() {
  using namespace config_range;
  static const ConfigFields<DdpgConfig> fields =
      ConfigFields<DdpgConfig>("ddpg")
          .layer_widths("actor_hidden", &DdpgConfig::actor_hidden)
          .layer_widths("critic_hidden", &DdpgConfig::critic_hidden)
          .number("actor_learning_rate", &DdpgConfig::actor_learning_rate, positive, "is not > 0")
          .number("critic_learning_rate", &DdpgConfig::critic_learning_rate, positive, "is not > 0")
          .number("gamma", &DdpgConfig::gamma, unit_closed, "is not in [0, 1]")
          .number("tau", &DdpgConfig::tau, unit_open_left, "is not in (0, 1]")
          .integer("batch_size", &DdpgConfig::batch_size, 1, config_limit::kMaxBatchSize)
          .integer("buffer_size", &DdpgConfig::buffer_size, 1, config_limit::kMaxBufferSize)
          .integer("learning_starts", &DdpgConfig::learning_starts, 0)
          .integer("policy_frequency", &DdpgConfig::policy_frequency, 1)
          .choice("noise", &DdpgConfig::noise, {"gaussian", "ou"})
          .number("noise_std", &DdpgConfig::noise_std, non_negative, "is not >= 0")
          .number("ou_theta", &DdpgConfig::ou_theta, non_negative, "is not >= 0")
          .number("ou_dt", &DdpgConfig::ou_dt, positive, "is not > 0")
          .number("reward_clip", &DdpgConfig::reward_clip, non_negative, "is < 0")
          .integer("checkpoint_every_episodes", &DdpgConfig::checkpoint_every_episodes, 1);
  return fields;
}

}  // namespace

DdpgConfig ddpg_config_from_json(const nlohmann::json& j, DdpgConfig base) { return ddpg_fields().apply(j, base); }

nlohmann::json to_json(const DdpgConfig& c) { return ddpg_fields().to_json(c); }

// ---------------------------------------------------------------------------------------------
// The agent
// ---------------------------------------------------------------------------------------------

namespace {

std::vector<int> sizes(int in, const std::vector<int>& hidden, int out) {
  std::vector<int> s{in};
  s.insert(s.end(), hidden.begin(), hidden.end());
  s.push_back(out);
  return s;
}

AdamConfig adam_config(double lr) { return AdamConfig{static_cast<float>(lr), 0.9f, 0.999f, 1e-8f}; }

void soft_update(Mlp& target, const Mlp& online, float tau) {
  target.params() += tau * (online.params() - target.params());
}

nlohmann::json params_json(const Mlp& net) {
  return floats_to_base64(net.params().data(), static_cast<size_t>(net.param_count()));
}

void params_restore(Mlp& net, const nlohmann::json& j, const std::string& what) {
  base64_to_floats(j.get<std::string>(), net.params().data(), static_cast<size_t>(net.param_count()), what);
}

}  // namespace

Ddpg::Ddpg(const DdpgConfig& config, int obs_dim, int action_dim, uint64_t seed)
    : config_(config), obs_dim_(obs_dim), action_dim_(action_dim), rng_(make_rng(seed, 4)) {
  if (obs_dim <= 0 || action_dim <= 0) {
    throw ConfigError("ddpg: obs_dim " + std::to_string(obs_dim) + " and action_dim " + std::to_string(action_dim) +
                      " must be > 0 (DDPG needs a continuous-action task)");
  }
  actor_ = Mlp(sizes(obs_dim, config_.actor_hidden, action_dim), rng_);
  critic_ = Mlp(sizes(obs_dim + action_dim, config_.critic_hidden, 1), rng_);
  actor_target_ = actor_;
  critic_target_ = critic_;
  actor_grad_ = Eigen::VectorXf::Zero(actor_.param_count());
  critic_grad_ = Eigen::VectorXf::Zero(critic_.param_count());
  actor_adam_ = Adam({ParamBlock{actor_.params().data(), actor_grad_.data(), actor_.param_count()}},
                     adam_config(config_.actor_learning_rate));
  critic_adam_ = Adam({ParamBlock{critic_.params().data(), critic_grad_.data(), critic_.param_count()}},
                      adam_config(config_.critic_learning_rate));
  replay_ = VectorReplayBuffer(config_.buffer_size, obs_dim, action_dim);
  batch_ = VectorReplayBatch(obs_dim, action_dim, config_.batch_size);
  ou_state_ = Eigen::VectorXf::Zero(action_dim);
}

std::vector<float> Ddpg::act_greedy(const std::vector<float>& obs) const {
  if (static_cast<int>(obs.size()) != obs_dim_) {
    throw ConfigError("ddpg: observation has " + std::to_string(obs.size()) + " values, expected " +
                      std::to_string(obs_dim_));
  }
  const Eigen::MatrixXf& out = actor_.forward(Eigen::Map<const Eigen::MatrixXf>(obs.data(), obs_dim_, 1), act_ws_);
  std::vector<float> a(static_cast<size_t>(action_dim_));
  for (int i = 0; i < action_dim_; ++i) a[static_cast<size_t>(i)] = std::tanh(out(i, 0));
  return a;
}

void Ddpg::reset_noise() { ou_state_.setZero(); }

std::vector<float> Ddpg::act(const std::vector<float>& obs) {
  std::vector<float> a(static_cast<size_t>(action_dim_));
  if (steps_ < config_.learning_starts) {
    for (float& x : a) x = static_cast<float>(2.0 * uniform01(rng_) - 1.0);
    return a;
  }
  a = act_greedy(obs);
  for (int i = 0; i < action_dim_; ++i) {
    double noise = 0.0;
    if (config_.noise == "ou") {
      ou_state_(i) += static_cast<float>(-config_.ou_theta * ou_state_(i) * config_.ou_dt +
                                         config_.noise_std * std::sqrt(config_.ou_dt) * standard_normal(rng_));
      noise = ou_state_(i);
    } else {
      noise = config_.noise_std * standard_normal(rng_);
    }
    a[static_cast<size_t>(i)] = static_cast<float>(std::clamp(a[static_cast<size_t>(i)] + noise, -1.0, 1.0));
  }
  return a;
}

float Ddpg::q_value(const std::vector<float>& obs, const std::vector<float>& action) const {
  if (static_cast<int>(obs.size()) != obs_dim_ || static_cast<int>(action.size()) != action_dim_) {
    throw ConfigError("ddpg: q_value of " + std::to_string(obs.size()) + "/" + std::to_string(action.size()) +
                      " values, expected obs_dim " + std::to_string(obs_dim_) + " / action_dim " +
                      std::to_string(action_dim_));
  }
  Eigen::VectorXf in(obs_dim_ + action_dim_);
  in << Eigen::Map<const Eigen::VectorXf>(obs.data(), obs_dim_),
      Eigen::Map<const Eigen::VectorXf>(action.data(), action_dim_);
  MlpWorkspace ws;
  return critic_.forward(in, ws)(0, 0);
}

std::optional<DdpgLosses> Ddpg::observe(const std::vector<float>& obs, const std::vector<float>& action, double reward,
                                        const std::vector<float>& next_obs, bool terminated) {
  replay_.add(obs, action, static_cast<float>(clip_reward(reward, config_.reward_clip)), next_obs, terminated);
  ++steps_;
  if (steps_ <= config_.learning_starts) return std::nullopt;
  return update_once();
}

DdpgLosses Ddpg::update_once() {
  replay_.sample(rng_, batch_);
  const int b = batch_.size();
  const float inv_b = 1.0f / static_cast<float>(b);

  // TD target from the target networks: y = r + gamma (1 - done) Q'(s', tanh(actor'(s'))).
  Eigen::MatrixXf critic_in(obs_dim_ + action_dim_, b);
  critic_in.topRows(obs_dim_) = batch_.next_obs;
  critic_in.bottomRows(action_dim_) = actor_target_.forward(batch_.next_obs, target_ws_).array().tanh().matrix();
  const Eigen::RowVectorXf q_next = critic_target_.forward(critic_in, target_ws_).row(0);
  const Eigen::RowVectorXf y = batch_.rewards.transpose().array() +
                               static_cast<float>(config_.gamma) * (1.0f - batch_.dones.transpose().array()) *
                                   q_next.array();

  critic_in.topRows(obs_dim_) = batch_.obs;
  critic_in.bottomRows(action_dim_) = batch_.actions;
  const Eigen::RowVectorXf diff = critic_.forward(critic_in, critic_ws_).row(0) - y;
  DdpgLosses losses;
  losses.critic_loss = diff.squaredNorm() * inv_b;
  const Eigen::MatrixXf grad_q = (2.0f * inv_b) * diff;  // d mean((q - y)^2) / dq
  critic_.backward(grad_q, critic_ws_, critic_grad_.data());
  critic_adam_.step();
  ++updates_;

  if (updates_ % config_.policy_frequency == 0) {
    // Actor: maximise Q(s, tanh(actor(s))); dQ/da comes from the critic's input gradient.
    const Eigen::MatrixXf action = actor_.forward(batch_.obs, actor_ws_).array().tanh().matrix();
    critic_in.bottomRows(action_dim_) = action;
    losses.actor_loss = -critic_.forward(critic_in, critic_ws_).row(0).sum() * inv_b;
    const Eigen::MatrixXf grad_loss_q = Eigen::MatrixXf::Constant(1, b, -inv_b);
    Eigen::MatrixXf grad_in;
    critic_.backward_input(grad_loss_q, critic_ws_, grad_in);
    const Eigen::MatrixXf grad_pre =
        grad_in.bottomRows(action_dim_).array() * (1.0f - action.array().square());  // tanh'
    actor_.backward(grad_pre, actor_ws_, actor_grad_.data());
    actor_adam_.step();
    soft_update(actor_target_, actor_, static_cast<float>(config_.tau));
    soft_update(critic_target_, critic_, static_cast<float>(config_.tau));
  }
  return losses;
}

nlohmann::json Ddpg::checkpoint() const {
  return {{"obs_dim", obs_dim_},
          {"action_dim", action_dim_},
          {"actor", params_json(actor_)},
          {"critic", params_json(critic_)},
          {"actor_target", params_json(actor_target_)},
          {"critic_target", params_json(critic_target_)},
          {"actor_adam", actor_adam_.state()},
          {"critic_adam", critic_adam_.state()},
          {"rng", rng_state(rng_)},
          {"ou_state", floats_to_base64(ou_state_.data(), static_cast<size_t>(ou_state_.size()))},
          {"replay", replay_.to_json()},
          {"steps", steps_},
          {"updates", updates_}};
}

void Ddpg::restore(const nlohmann::json& state) {
  try {
    if (state.at("obs_dim").get<int>() != obs_dim_ || state.at("action_dim").get<int>() != action_dim_) {
      throw ConfigError("checkpoint.ddpg: obs_dim/action_dim " + state.at("obs_dim").dump() + "/" +
                        state.at("action_dim").dump() + " do not match this task's " + std::to_string(obs_dim_) +
                        "/" + std::to_string(action_dim_));
    }
    params_restore(actor_, state.at("actor"), "checkpoint.ddpg.actor");
    params_restore(critic_, state.at("critic"), "checkpoint.ddpg.critic");
    params_restore(actor_target_, state.at("actor_target"), "checkpoint.ddpg.actor_target");
    params_restore(critic_target_, state.at("critic_target"), "checkpoint.ddpg.critic_target");
    actor_adam_.restore(state.at("actor_adam"));
    critic_adam_.restore(state.at("critic_adam"));
    rng_restore(rng_, state.at("rng").get<std::string>());
    base64_to_floats(state.at("ou_state").get<std::string>(), ou_state_.data(), static_cast<size_t>(ou_state_.size()),
                     "checkpoint.ddpg.ou_state");
    replay_.restore(state.at("replay"));
    steps_ = state.at("steps").get<int64_t>();
    updates_ = state.at("updates").get<int64_t>();
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(std::string("checkpoint.ddpg: malformed: ") + e.what());
  }
}

nlohmann::json Ddpg::policy() const {
  return {{"learner", "ddpg"},
          {"obs_dim", obs_dim_},
          {"action_dim", action_dim_},
          {"output_activation", "tanh"},
          {"network", actor_.to_json()}};
}

DdpgPolicy::DdpgPolicy(const nlohmann::json& policy) {
  try {
    if (policy.value("learner", "") != "ddpg") throw ConfigError("policy.learner: is not \"ddpg\"");
    net_ = Mlp::from_json(policy.at("network"));
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(std::string("policy: malformed ddpg policy: ") + e.what());
  }
}

std::vector<float> Ddpg::policy_act(const nlohmann::json& policy, const std::vector<float>& obs) {
  return DdpgPolicy(policy).act(obs);
}

std::vector<float> DdpgPolicy::act(const std::vector<float>& obs) const {
  if (static_cast<int>(obs.size()) != obs_dim()) {
    throw ConfigError("ddpg policy: observation has " + std::to_string(obs.size()) + " values, expected " +
                      std::to_string(obs_dim()));
  }
  const Eigen::MatrixXf& out = net_.forward(Eigen::Map<const Eigen::MatrixXf>(obs.data(), obs_dim(), 1), ws_);
  std::vector<float> a(static_cast<size_t>(action_dim()));
  for (int i = 0; i < action_dim(); ++i) a[static_cast<size_t>(i)] = std::tanh(out(i, 0));
  return a;
}

// ---------------------------------------------------------------------------------------------
// Training loop
// ---------------------------------------------------------------------------------------------

void train_ddpg(Env& env, const DdpgConfig& config, uint64_t seed, TrainContext& ctx, const nlohmann::json* resume) {
  const EnvSpec& spec = env.spec();
  Ddpg agent(config, spec.obs_dim, spec.action_dim, seed);
  int64_t total_steps = 0;
  int64_t episodes = 0;

  auto state = [&] {
    return nlohmann::json{{"learner", "ddpg"},
                          {"agent", agent.checkpoint()},
                          {"loop", {{"total_steps", total_steps}, {"episodes", episodes}}}};
  };
  if (resume != nullptr) {
    try {
      agent.restore(resume->at("agent"));
      total_steps = resume->at("loop").at("total_steps").get<int64_t>();
      episodes = resume->at("loop").at("episodes").get<int64_t>();
    } catch (const nlohmann::json::exception& e) {
      throw ConfigError(std::string("checkpoint: malformed training state: ") + e.what());
    }
  }

  train_then_save([&] {
    while (!ctx.should_stop(total_steps, episodes)) {
      std::vector<float> obs = env.reset();
      agent.reset_noise();
      EpisodeStats stats;
      stats.episode = episodes;
      double critic_loss_sum = 0.0;
      double actor_loss_sum = 0.0;
      int64_t critic_count = 0;
      int64_t actor_count = 0;
      bool finished = false;
      while (!ctx.should_stop(total_steps, episodes)) {
        const std::vector<float> action = agent.act(obs);
        StepResult result = env.step(action);
        ++total_steps;
        ++stats.steps;
        stats.episode_return += result.reward;
        if (result.fell) ++stats.falls;
        if (const auto losses = agent.observe(obs, action, result.reward, result.obs, result.terminated)) {
          critic_loss_sum += losses->critic_loss;
          ++critic_count;
          if (losses->actor_loss) {
            actor_loss_sum += *losses->actor_loss;
            ++actor_count;
          }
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
      stats.reward_window = stats.steps > 0 ? stats.episode_return / static_cast<double>(stats.steps) : 0.0;
      stats.extra = {{"updates", agent.updates()}};
      if (critic_count > 0) stats.extra["losses/qf_loss"] = critic_loss_sum / static_cast<double>(critic_count);
      if (actor_count > 0) stats.extra["losses/actor_loss"] = actor_loss_sum / static_cast<double>(actor_count);
      ctx.on_episode(stats);
      if (episodes % config.checkpoint_every_episodes == 0) ctx.save(state(), agent.policy());
    }
  }, [&] { ctx.save(state(), agent.policy()); });
}

}  // namespace gaitlab::host
