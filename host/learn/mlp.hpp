#pragma once
// A float multilayer perceptron: ReLU hidden layers, linear output. Samples are columns, so a batch
// is one matrix and every layer is one matrix-matrix product. All weights and biases live in one
// flat vector (layer by layer: W column-major, then b) so an optimiser, a target-network copy or a
// checkpoint treats them as a single block.
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "host/learn/rng.hpp"

namespace gaitlab::host {

// Per-caller scratch: activations of the last forward pass and the backpropagated deltas. Reused
// across calls; it reallocates only when the batch size changes.
struct MlpWorkspace {
  std::vector<Eigen::MatrixXf> activations;  // [0] = input, [L] = output
  std::vector<Eigen::MatrixXf> deltas;       // dLoss/dpre-activation per layer
};

class Mlp {
 public:
  Mlp() = default;
  // layer_sizes = {inputs, hidden..., outputs}; He-normal for ReLU layers, Xavier-uniform for the
  // linear output layer, zero biases.
  Mlp(std::vector<int> layer_sizes, Rng& rng);

  int input_size() const { return sizes_.front(); }
  int output_size() const { return sizes_.back(); }
  int layer_count() const { return static_cast<int>(sizes_.size()) - 1; }
  const std::vector<int>& layer_sizes() const { return sizes_; }
  Eigen::Index param_count() const { return params_.size(); }
  Eigen::VectorXf& params() { return params_; }
  const Eigen::VectorXf& params() const { return params_; }

  Eigen::Map<const Eigen::MatrixXf> weight(int layer) const;
  Eigen::Map<const Eigen::VectorXf> bias(int layer) const;

  // x: input_size x batch. Returns ws.activations.back() (output_size x batch).
  const Eigen::MatrixXf& forward(const Eigen::Ref<const Eigen::MatrixXf>& x, MlpWorkspace& ws) const;
  // After forward(x, ws): grad_out = dLoss/doutput (output_size x batch). Writes dLoss/dparams
  // (param_count floats, same layout as params()) into grad, overwriting it.
  void backward(const Eigen::Ref<const Eigen::MatrixXf>& grad_out, MlpWorkspace& ws, float* grad) const;
  // After forward(x, ws): dLoss/dinput (input_size x batch) into grad_input, parameters untouched.
  // DDPG's actor step needs dQ/da, the gradient of the critic with respect to its action inputs.
  void backward_input(const Eigen::Ref<const Eigen::MatrixXf>& grad_out, MlpWorkspace& ws,
                      Eigen::MatrixXf& grad_input) const;

  // {"layers":[6,24,...],"hidden_activation":"relu","output_activation":"linear",
  //  "weights":[[[row]...]...],"biases":[[...]...]} - readable, exact for floats.
  nlohmann::json to_json() const;
  // Throws ConfigError naming the field on a malformed network.
  static Mlp from_json(const nlohmann::json& j);

 private:
  std::vector<int> sizes_;
  std::vector<Eigen::Index> offsets_;  // start of layer l's W in params_; b follows W
  Eigen::VectorXf params_;

  void layout(std::vector<int> layer_sizes);
  Eigen::Map<Eigen::MatrixXf> weight_mut(int layer);
  Eigen::Map<Eigen::VectorXf> bias_mut(int layer);
};

}  // namespace gaitlab::host
