#pragma once
// Running per-component mean and standard deviation (Welford), for state normalisation (ARS V2,
// observation scaling). Accumulated in double: millions of walker states in float would drift.
// Partial statistics from parallel workers are combined with merge() (Chan et al.), in a fixed
// order, so a parallel run gives the same numbers as a serial one.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/config/config_error.hpp"

namespace gaitlab::host {

class RunningNormalizer {
 public:
  RunningNormalizer() = default;
  explicit RunningNormalizer(int dim) : mean_(static_cast<size_t>(dim), 0.0), m2_(static_cast<size_t>(dim), 0.0) {}

  int dim() const { return static_cast<int>(mean_.size()); }
  int64_t count() const { return count_; }
  const std::vector<double>& mean() const { return mean_; }

  void update(const float* x) {
    ++count_;
    const double n = static_cast<double>(count_);
    for (size_t i = 0; i < mean_.size(); ++i) {
      const double d = static_cast<double>(x[i]) - mean_[i];
      mean_[i] += d / n;
      m2_[i] += d * (static_cast<double>(x[i]) - mean_[i]);
    }
  }
  void update(const std::vector<float>& x) {
    check_dim(x.size());
    update(x.data());
  }

  void merge(const RunningNormalizer& other) {
    if (other.count_ == 0) return;
    check_dim(other.mean_.size());
    if (count_ == 0) {
      *this = other;
      return;
    }
    const double na = static_cast<double>(count_);
    const double nb = static_cast<double>(other.count_);
    const double n = na + nb;
    for (size_t i = 0; i < mean_.size(); ++i) {
      const double d = other.mean_[i] - mean_[i];
      mean_[i] += d * nb / n;
      m2_[i] += other.m2_[i] + d * d * na * nb / n;
    }
    count_ += other.count_;
  }

  // Population variance (divides by n), 0 before two samples.
  double variance(int i) const {
    return count_ < 2 ? 0.0 : m2_[static_cast<size_t>(i)] / static_cast<double>(count_);
  }
  // A component that never varied (or too few samples) gets std 1, so it passes through centred
  // instead of being blown up by a near-zero divisor (as the ARS reference code does).
  double std_dev(int i) const {
    const double v = variance(i);
    return v < 1e-8 ? 1.0 : std::sqrt(v);
  }
  std::vector<double> std_devs() const {
    std::vector<double> s(mean_.size());
    for (int i = 0; i < dim(); ++i) s[static_cast<size_t>(i)] = std_dev(i);
    return s;
  }

  // Doubles round-trip exactly through nlohmann::json, so a restored run continues bit for bit.
  nlohmann::json to_json() const { return {{"count", count_}, {"mean", mean_}, {"m2", m2_}}; }
  static RunningNormalizer from_json(const nlohmann::json& j, int expected_dim) {
    try {
      RunningNormalizer n;
      n.count_ = j.at("count").get<int64_t>();
      n.mean_ = j.at("mean").get<std::vector<double>>();
      n.m2_ = j.at("m2").get<std::vector<double>>();
      if (n.count_ < 0 || n.mean_.size() != static_cast<size_t>(expected_dim) || n.m2_.size() != n.mean_.size()) {
        throw ConfigError("normalizer: count " + std::to_string(n.count_) + " / dim " +
                          std::to_string(n.mean_.size()) + " do not fit dim " + std::to_string(expected_dim));
      }
      return n;
    } catch (const nlohmann::json::exception& e) {
      throw ConfigError(std::string("normalizer: malformed: ") + e.what());
    }
  }

 private:
  std::vector<double> mean_;
  std::vector<double> m2_;  // sum of squared deviations from the running mean
  int64_t count_ = 0;

  void check_dim(size_t n) const {
    if (n != mean_.size()) {
      throw ConfigError("normalizer: vector of " + std::to_string(n) + " values, expected " +
                        std::to_string(mean_.size()));
    }
  }
};

}  // namespace gaitlab::host
