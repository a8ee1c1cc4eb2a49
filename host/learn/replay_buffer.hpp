#pragma once
// Fixed-capacity ring of transitions in one preallocated matrix; a sample writes
// into a caller-owned ReplayBatch of fixed size, so an update allocates nothing.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "host/learn/blob.hpp"
#include "host/config/config_error.hpp"
#include "host/learn/rng.hpp"

namespace gaitlab::host {

struct ReplayBatch {
  Eigen::MatrixXf obs;       // obs_dim x batch
  Eigen::VectorXi actions;   // batch
  Eigen::VectorXf rewards;   // batch
  Eigen::MatrixXf next_obs;  // obs_dim x batch
  Eigen::VectorXf dones;     // batch; 1 where the episode terminated (no bootstrap)

  ReplayBatch() = default;
  ReplayBatch(int obs_dim, int batch)
      : obs(obs_dim, batch), actions(batch), rewards(batch), next_obs(obs_dim, batch), dones(batch) {}
  int size() const { return static_cast<int>(actions.size()); }
};

class ReplayBuffer {
 public:
  ReplayBuffer() = default;
  ReplayBuffer(int capacity, int obs_dim) : obs_dim_(obs_dim) {
    if (capacity <= 0 || obs_dim <= 0) {
      throw ConfigError("replay_buffer: capacity " + std::to_string(capacity) + " and obs_dim " +
                        std::to_string(obs_dim) + " must be > 0");
    }
    data_.resize(record_size(), capacity);
  }

  int capacity() const { return static_cast<int>(data_.cols()); }
  int obs_dim() const { return obs_dim_; }
  int size() const { return size_; }
  int64_t added() const { return added_; }

  // Overwrites the oldest transition once full. obs/next_obs must hold obs_dim() values.
  void add(const float* obs, int action, float reward, const float* next_obs, bool done) {
    auto record = data_.col(next_);
    record.segment(0, obs_dim_) = Eigen::Map<const Eigen::VectorXf>(obs, obs_dim_);
    record.segment(obs_dim_, obs_dim_) = Eigen::Map<const Eigen::VectorXf>(next_obs, obs_dim_);
    record(2 * obs_dim_) = static_cast<float>(action);  // exact for any action index below 2^24
    record(2 * obs_dim_ + 1) = reward;
    record(2 * obs_dim_ + 2) = done ? 1.0f : 0.0f;
    next_ = (next_ + 1) % capacity();
    if (size_ < capacity()) ++size_;
    ++added_;
  }
  void add(const std::vector<float>& obs, int action, float reward, const std::vector<float>& next_obs, bool done) {
    if (static_cast<int>(obs.size()) != obs_dim() || static_cast<int>(next_obs.size()) != obs_dim()) {
      throw ConfigError("replay_buffer: observation of " + std::to_string(obs.size()) + " values, expected " +
                        std::to_string(obs_dim()));
    }
    add(obs.data(), action, reward, next_obs.data(), done);
  }

  // Uniform with replacement over the stored transitions (as SB3 and CleanRL do); fills all of out.
  // Precondition: size() > 0 and out.obs has obs_dim() rows.
  void sample(Rng& rng, ReplayBatch& out) const {
    for (int b = 0; b < out.size(); ++b) {
      const auto record = data_.col(static_cast<Eigen::Index>(uniform_index(rng, size_)));
      out.obs.col(b) = record.segment(0, obs_dim_);
      out.next_obs.col(b) = record.segment(obs_dim_, obs_dim_);
      out.actions(b) = static_cast<int>(record(2 * obs_dim_));
      out.rewards(b) = record(2 * obs_dim_ + 1);
      out.dones(b) = record(2 * obs_dim_ + 2);
    }
  }

  // The transition in ring slot `slot` (not age order), for tests and inspection.
  int action_at(int slot) const { return static_cast<int>(data_(2 * obs_dim_, slot)); }
  float reward_at(int slot) const { return data_(2 * obs_dim_ + 1, slot); }

  nlohmann::json to_json() const {
    return {{"capacity", capacity()}, {"obs_dim", obs_dim()}, {"size", size_}, {"next", next_}, {"added", added_},
            {"layout", "obs,next_obs,action,reward,done per transition, float32 little-endian"},
            {"records", floats_to_base64(data_.data(), static_cast<size_t>(record_size()) * static_cast<size_t>(size_))}};
  }

  // The buffer must already have the capacity and obs_dim recorded in j.
  void restore(const nlohmann::json& j) {
    try {
      if (j.at("capacity").get<int>() != capacity() || j.at("obs_dim").get<int>() != obs_dim()) {
        throw ConfigError("checkpoint.replay: capacity " + j.at("capacity").dump() + " / obs_dim " +
                          j.at("obs_dim").dump() + " do not match this run's " + std::to_string(capacity()) +
                          " / " + std::to_string(obs_dim()));
      }
      const int n = j.at("size").get<int>();
      const int next = j.at("next").get<int>();
      if (n < 0 || n > capacity() || next < 0 || next >= capacity()) {
        throw ConfigError("checkpoint.replay.size: " + std::to_string(n) + " is out of range");
      }
      base64_to_floats(j.at("records").get<std::string>(), data_.data(),
                       static_cast<size_t>(record_size()) * static_cast<size_t>(n), "checkpoint.replay.records");
      size_ = n;
      next_ = next;
      added_ = j.at("added").get<int64_t>();
    } catch (const nlohmann::json::exception& e) {
      throw ConfigError(std::string("checkpoint.replay: malformed: ") + e.what());
    }
  }

 private:
  // One column per transition (obs, next_obs, action, reward, done): a sample touches one or two
  // cache lines instead of five scattered arrays, which dominates sampling from a 1e5 buffer.
  Eigen::MatrixXf data_;
  int obs_dim_ = 0;
  int size_ = 0;
  int next_ = 0;  // slot the next add() writes
  int64_t added_ = 0;

  Eigen::Index record_size() const { return 2 * Eigen::Index{obs_dim_} + 3; }
};

// The continuous-action sibling (DDPG): same one-column-per-transition ring, with an action vector
// of action_dim floats in place of the index.
struct VectorReplayBatch {
  Eigen::MatrixXf obs;       // obs_dim x batch
  Eigen::MatrixXf actions;   // action_dim x batch
  Eigen::VectorXf rewards;   // batch
  Eigen::MatrixXf next_obs;  // obs_dim x batch
  Eigen::VectorXf dones;     // batch; 1 where the episode terminated (no bootstrap)

  VectorReplayBatch() = default;
  VectorReplayBatch(int obs_dim, int action_dim, int batch)
      : obs(obs_dim, batch), actions(action_dim, batch), rewards(batch), next_obs(obs_dim, batch), dones(batch) {}
  int size() const { return static_cast<int>(rewards.size()); }
};

class VectorReplayBuffer {
 public:
  VectorReplayBuffer() = default;
  VectorReplayBuffer(int capacity, int obs_dim, int action_dim) : obs_dim_(obs_dim), action_dim_(action_dim) {
    if (capacity <= 0 || obs_dim <= 0 || action_dim <= 0) {
      throw ConfigError("replay_buffer: capacity " + std::to_string(capacity) + ", obs_dim " +
                        std::to_string(obs_dim) + " and action_dim " + std::to_string(action_dim) + " must be > 0");
    }
    data_.resize(record_size(), capacity);
  }

  int capacity() const { return static_cast<int>(data_.cols()); }
  int obs_dim() const { return obs_dim_; }
  int action_dim() const { return action_dim_; }
  int size() const { return size_; }
  int64_t added() const { return added_; }

  void add(const std::vector<float>& obs, const std::vector<float>& action, float reward,
           const std::vector<float>& next_obs, bool done) {
    if (static_cast<int>(obs.size()) != obs_dim_ || static_cast<int>(next_obs.size()) != obs_dim_ ||
        static_cast<int>(action.size()) != action_dim_) {
      throw ConfigError("replay_buffer: transition of " + std::to_string(obs.size()) + "/" +
                        std::to_string(action.size()) + " values, expected obs_dim " + std::to_string(obs_dim_) +
                        " / action_dim " + std::to_string(action_dim_));
    }
    auto record = data_.col(next_);
    record.segment(0, obs_dim_) = Eigen::Map<const Eigen::VectorXf>(obs.data(), obs_dim_);
    record.segment(obs_dim_, obs_dim_) = Eigen::Map<const Eigen::VectorXf>(next_obs.data(), obs_dim_);
    record.segment(2 * obs_dim_, action_dim_) = Eigen::Map<const Eigen::VectorXf>(action.data(), action_dim_);
    record(2 * obs_dim_ + action_dim_) = reward;
    record(2 * obs_dim_ + action_dim_ + 1) = done ? 1.0f : 0.0f;
    next_ = (next_ + 1) % capacity();
    if (size_ < capacity()) ++size_;
    ++added_;
  }

  // Uniform with replacement, like ReplayBuffer::sample. Precondition: size() > 0.
  void sample(Rng& rng, VectorReplayBatch& out) const {
    for (int b = 0; b < out.size(); ++b) {
      const auto record = data_.col(static_cast<Eigen::Index>(uniform_index(rng, size_)));
      out.obs.col(b) = record.segment(0, obs_dim_);
      out.next_obs.col(b) = record.segment(obs_dim_, obs_dim_);
      out.actions.col(b) = record.segment(2 * obs_dim_, action_dim_);
      out.rewards(b) = record(2 * obs_dim_ + action_dim_);
      out.dones(b) = record(2 * obs_dim_ + action_dim_ + 1);
    }
  }

  nlohmann::json to_json() const {
    return {{"capacity", capacity()}, {"obs_dim", obs_dim_}, {"action_dim", action_dim_}, {"size", size_},
            {"next", next_}, {"added", added_},
            {"layout", "obs,next_obs,action[action_dim],reward,done per transition, float32 little-endian"},
            {"records", floats_to_base64(data_.data(), static_cast<size_t>(record_size()) * static_cast<size_t>(size_))}};
  }

  void restore(const nlohmann::json& j) {
    try {
      if (j.at("capacity").get<int>() != capacity() || j.at("obs_dim").get<int>() != obs_dim_ ||
          j.at("action_dim").get<int>() != action_dim_) {
        throw ConfigError("checkpoint.replay: capacity/obs_dim/action_dim " + j.at("capacity").dump() + "/" +
                          j.at("obs_dim").dump() + "/" + j.at("action_dim").dump() + " do not match this run's");
      }
      const int n = j.at("size").get<int>();
      const int next = j.at("next").get<int>();
      if (n < 0 || n > capacity() || next < 0 || next >= capacity()) {
        throw ConfigError("checkpoint.replay.size: " + std::to_string(n) + " is out of range");
      }
      base64_to_floats(j.at("records").get<std::string>(), data_.data(),
                       static_cast<size_t>(record_size()) * static_cast<size_t>(n), "checkpoint.replay.records");
      size_ = n;
      next_ = next;
      added_ = j.at("added").get<int64_t>();
    } catch (const nlohmann::json::exception& e) {
      throw ConfigError(std::string("checkpoint.replay: malformed: ") + e.what());
    }
  }

 private:
  Eigen::MatrixXf data_;
  int obs_dim_ = 0;
  int action_dim_ = 0;
  int size_ = 0;
  int next_ = 0;
  int64_t added_ = 0;

  Eigen::Index record_size() const { return 2 * Eigen::Index{obs_dim_} + action_dim_ + 2; }
};

}  // namespace gaitlab::host
