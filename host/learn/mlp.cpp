#include "host/learn/mlp.hpp"

#include <cmath>
#include <string>

#include "host/config/config_error.hpp"

namespace gaitlab::host {

void Mlp::layout(std::vector<int> layer_sizes) {
  if (layer_sizes.size() < 2) throw ConfigError("mlp.layers: needs at least an input and an output size");
  for (int s : layer_sizes) {
    if (s <= 0) throw ConfigError("mlp.layers: size " + std::to_string(s) + " is not > 0");
  }
  sizes_ = std::move(layer_sizes);
  offsets_.clear();
  Eigen::Index total = 0;
  for (int l = 0; l < layer_count(); ++l) {
    offsets_.push_back(total);
    total += Eigen::Index{sizes_[l + 1]} * sizes_[l] + sizes_[l + 1];
  }
  params_ = Eigen::VectorXf::Zero(total);
}

Mlp::Mlp(std::vector<int> layer_sizes, Rng& rng) {
  layout(std::move(layer_sizes));
  for (int l = 0; l < layer_count(); ++l) {
    const int fan_in = sizes_[l];
    const int fan_out = sizes_[l + 1];
    auto w = weight_mut(l);
    const bool is_output = l + 1 == layer_count();
    // He keeps ReLU activations' variance constant with depth; Xavier suits the linear Q head.
    const double he_std = std::sqrt(2.0 / fan_in);
    const double xavier_limit = std::sqrt(6.0 / (fan_in + fan_out));
    for (Eigen::Index c = 0; c < w.cols(); ++c) {
      for (Eigen::Index r = 0; r < w.rows(); ++r) {
        w(r, c) = static_cast<float>(is_output ? (2.0 * uniform01(rng) - 1.0) * xavier_limit
                                               : standard_normal(rng) * he_std);
      }
    }
  }
}

Eigen::Map<const Eigen::MatrixXf> Mlp::weight(int layer) const {
  return {params_.data() + offsets_[layer], sizes_[layer + 1], sizes_[layer]};
}
Eigen::Map<const Eigen::VectorXf> Mlp::bias(int layer) const {
  return {params_.data() + offsets_[layer] + Eigen::Index{sizes_[layer + 1]} * sizes_[layer], sizes_[layer + 1]};
}
Eigen::Map<Eigen::MatrixXf> Mlp::weight_mut(int layer) {
  return {params_.data() + offsets_[layer], sizes_[layer + 1], sizes_[layer]};
}
Eigen::Map<Eigen::VectorXf> Mlp::bias_mut(int layer) {
  return {params_.data() + offsets_[layer] + Eigen::Index{sizes_[layer + 1]} * sizes_[layer], sizes_[layer + 1]};
}

const Eigen::MatrixXf& Mlp::forward(const Eigen::Ref<const Eigen::MatrixXf>& x, MlpWorkspace& ws) const {
  const int layers = layer_count();
  ws.activations.resize(static_cast<size_t>(layers) + 1);
  ws.activations[0] = x;  // same size each call: no allocation
  for (int l = 0; l < layers; ++l) {
    Eigen::MatrixXf& out = ws.activations[static_cast<size_t>(l) + 1];
    out.resize(sizes_[l + 1], x.cols());
    out.noalias() = weight(l) * ws.activations[static_cast<size_t>(l)];
    out.colwise() += bias(l);
    if (l + 1 < layers) out = out.cwiseMax(0.0f);
  }
  return ws.activations.back();
}

void Mlp::backward(const Eigen::Ref<const Eigen::MatrixXf>& grad_out, MlpWorkspace& ws, float* grad) const {
  const int layers = layer_count();
  ws.deltas.resize(static_cast<size_t>(layers));
  ws.deltas[static_cast<size_t>(layers) - 1] = grad_out;
  for (int l = layers - 1; l >= 0; --l) {
    const Eigen::MatrixXf& delta = ws.deltas[static_cast<size_t>(l)];
    const Eigen::MatrixXf& input = ws.activations[static_cast<size_t>(l)];
    Eigen::Map<Eigen::MatrixXf> grad_w(grad + offsets_[l], sizes_[l + 1], sizes_[l]);
    Eigen::Map<Eigen::VectorXf> grad_b(grad + offsets_[l] + Eigen::Index{sizes_[l + 1]} * sizes_[l], sizes_[l + 1]);
    grad_w.noalias() = delta * input.transpose();
    grad_b = delta.rowwise().sum();
    if (l > 0) {
      Eigen::MatrixXf& prev = ws.deltas[static_cast<size_t>(l) - 1];
      prev.resize(sizes_[l], delta.cols());
      prev.noalias() = weight(l).transpose() * delta;
      // input is the ReLU output of layer l-1: its derivative is 1 exactly where it is positive.
      prev = (input.array() > 0.0f).select(prev, 0.0f);
    }
  }
}

void Mlp::backward_input(const Eigen::Ref<const Eigen::MatrixXf>& grad_out, MlpWorkspace& ws,
                         Eigen::MatrixXf& grad_input) const {
  const int layers = layer_count();
  ws.deltas.resize(static_cast<size_t>(layers));
  ws.deltas[static_cast<size_t>(layers) - 1] = grad_out;
  for (int l = layers - 1; l > 0; --l) {
    Eigen::MatrixXf& prev = ws.deltas[static_cast<size_t>(l) - 1];
    prev.resize(sizes_[l], grad_out.cols());
    prev.noalias() = weight(l).transpose() * ws.deltas[static_cast<size_t>(l)];
    prev = (ws.activations[static_cast<size_t>(l)].array() > 0.0f).select(prev, 0.0f);
  }
  grad_input.resize(sizes_[0], grad_out.cols());
  grad_input.noalias() = weight(0).transpose() * ws.deltas[0];
}

nlohmann::json Mlp::to_json() const {
  nlohmann::json weights = nlohmann::json::array();
  nlohmann::json biases = nlohmann::json::array();
  for (int l = 0; l < layer_count(); ++l) {
    const auto w = weight(l);
    nlohmann::json rows = nlohmann::json::array();
    for (Eigen::Index r = 0; r < w.rows(); ++r) {
      std::vector<float> row(static_cast<size_t>(w.cols()));
      for (Eigen::Index c = 0; c < w.cols(); ++c) row[static_cast<size_t>(c)] = w(r, c);
      rows.push_back(row);
    }
    weights.push_back(std::move(rows));
    const auto b = bias(l);
    biases.push_back(std::vector<float>(b.data(), b.data() + b.size()));
  }
  return {{"layers", sizes_},
          {"hidden_activation", "relu"},
          {"output_activation", "linear"},
          {"weights", std::move(weights)},
          {"biases", std::move(biases)}};
}

Mlp Mlp::from_json(const nlohmann::json& j) {
  try {
    Mlp net;
    net.layout(j.at("layers").get<std::vector<int>>());
    if (j.value("hidden_activation", "relu") != "relu" || j.value("output_activation", "linear") != "linear") {
      throw ConfigError("mlp: only relu hidden / linear output networks are supported");
    }
    const auto& weights = j.at("weights");
    const auto& biases = j.at("biases");
    if (!weights.is_array() || !biases.is_array() || weights.size() != static_cast<size_t>(net.layer_count()) ||
        biases.size() != static_cast<size_t>(net.layer_count())) {
      throw ConfigError("mlp.weights: expected " + std::to_string(net.layer_count()) + " layers");
    }
    for (int l = 0; l < net.layer_count(); ++l) {
      auto w = net.weight_mut(l);
      const auto& rows = weights[static_cast<size_t>(l)];
      if (rows.size() != static_cast<size_t>(w.rows())) {
        throw ConfigError("mlp.weights[" + std::to_string(l) + "]: has " + std::to_string(rows.size()) +
                          " rows, expected " + std::to_string(w.rows()));
      }
      for (Eigen::Index r = 0; r < w.rows(); ++r) {
        const auto row = rows[static_cast<size_t>(r)].get<std::vector<float>>();
        if (row.size() != static_cast<size_t>(w.cols())) {
          throw ConfigError("mlp.weights[" + std::to_string(l) + "][" + std::to_string(r) + "]: has " +
                            std::to_string(row.size()) + " columns, expected " + std::to_string(w.cols()));
        }
        for (Eigen::Index c = 0; c < w.cols(); ++c) w(r, c) = row[static_cast<size_t>(c)];
      }
      const auto b = biases[static_cast<size_t>(l)].get<std::vector<float>>();
      auto bm = net.bias_mut(l);
      if (b.size() != static_cast<size_t>(bm.size())) {
        throw ConfigError("mlp.biases[" + std::to_string(l) + "]: has " + std::to_string(b.size()) +
                          " values, expected " + std::to_string(bm.size()));
      }
      for (Eigen::Index i = 0; i < bm.size(); ++i) bm(i) = b[static_cast<size_t>(i)];
    }
    return net;
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(std::string("mlp: malformed network json: ") + e.what());
  }
}

}  // namespace gaitlab::host
