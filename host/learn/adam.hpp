#pragma once
// Adam (Kingma & Ba 2015) over a list of parameter blocks, with bias correction computed the way
// PyTorch's torch.optim.Adam does, so learning rates carry over from Python code.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "host/learn/blob.hpp"
#include "host/config/config_error.hpp"

namespace gaitlab::host {

struct AdamConfig {
  float learning_rate = 1e-3f;  // step size
  float beta1 = 0.9f;           // decay of the first-moment (mean) estimate
  float beta2 = 0.999f;         // decay of the second-moment (uncentred variance) estimate
  float eps = 1e-8f;            // added to sqrt(v) so flat directions do not divide by zero
};

// One tensor to optimise: the caller owns both arrays and keeps them alive and in place.
struct ParamBlock {
  float* value = nullptr;
  const float* grad = nullptr;
  Eigen::Index size = 0;
};

class Adam {
 public:
  Adam() = default;
  Adam(std::vector<ParamBlock> blocks, AdamConfig config) : blocks_(std::move(blocks)), config_(config) {
    for (const ParamBlock& b : blocks_) {
      m_.push_back(Eigen::VectorXf::Zero(b.size));
      v_.push_back(Eigen::VectorXf::Zero(b.size));
    }
  }

  // One update from the gradients currently in the blocks' grad arrays.
  void step() {
    ++t_;
    const double t = static_cast<double>(t_);
    const float bias1 = static_cast<float>(1.0 - std::pow(static_cast<double>(config_.beta1), t));
    const float sqrt_bias2 = static_cast<float>(std::sqrt(1.0 - std::pow(static_cast<double>(config_.beta2), t)));
    const float step_size = config_.learning_rate / bias1;
    for (size_t i = 0; i < blocks_.size(); ++i) {
      Eigen::Map<Eigen::VectorXf> value(blocks_[i].value, blocks_[i].size);
      Eigen::Map<const Eigen::VectorXf> grad(blocks_[i].grad, blocks_[i].size);
      m_[i] = config_.beta1 * m_[i] + (1.0f - config_.beta1) * grad;
      v_[i] = config_.beta2 * v_[i] + (1.0f - config_.beta2) * grad.cwiseAbs2();
      value.array() -= step_size * m_[i].array() / (v_[i].array().sqrt() / sqrt_bias2 + config_.eps);
    }
  }

  int64_t steps() const { return t_; }
  const AdamConfig& config() const { return config_; }
  void set_learning_rate(float lr) { config_.learning_rate = lr; }

  // Moments and step count; the parameters themselves are saved by their owner.
  nlohmann::json state() const {
    nlohmann::json m = nlohmann::json::array();
    nlohmann::json v = nlohmann::json::array();
    for (size_t i = 0; i < blocks_.size(); ++i) {
      m.push_back(floats_to_base64(m_[i].data(), static_cast<size_t>(m_[i].size())));
      v.push_back(floats_to_base64(v_[i].data(), static_cast<size_t>(v_[i].size())));
    }
    return {{"t", t_}, {"m", std::move(m)}, {"v", std::move(v)}};
  }

  void restore(const nlohmann::json& j) {
    try {
      const auto& m = j.at("m");
      const auto& v = j.at("v");
      if (m.size() != blocks_.size() || v.size() != blocks_.size()) {
        throw ConfigError("checkpoint.adam: has " + std::to_string(m.size()) + " blocks, expected " +
                          std::to_string(blocks_.size()));
      }
      for (size_t i = 0; i < blocks_.size(); ++i) {
        base64_to_floats(m[i].get<std::string>(), m_[i].data(), static_cast<size_t>(m_[i].size()), "checkpoint.adam.m");
        base64_to_floats(v[i].get<std::string>(), v_[i].data(), static_cast<size_t>(v_[i].size()), "checkpoint.adam.v");
      }
      t_ = j.at("t").get<int64_t>();
    } catch (const nlohmann::json::exception& e) {
      throw ConfigError(std::string("checkpoint.adam: malformed: ") + e.what());
    }
  }

 private:
  std::vector<ParamBlock> blocks_;
  AdamConfig config_;
  std::vector<Eigen::VectorXf> m_;
  std::vector<Eigen::VectorXf> v_;
  int64_t t_ = 0;
};

}  // namespace gaitlab::host
