#pragma once
// Fixed-capacity rings of transitions in one preallocated matrix; a sample writes into a caller-owned
// batch of fixed size, so an update allocates nothing. ReplayBuffer holds discrete actions (DQN),
// VectorReplayBuffer continuous ones (DDPG); both keep their records in one TransitionRing.
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "host/config/config_error.hpp"
#include "host/learn/blob.hpp"
#include "host/learn/rng.hpp"

namespace gaitlab::host {

// One column per transition: obs, next_obs, action[action_width], reward, done. A sample touches one
// or two cache lines instead of five scattered arrays, which dominates sampling from a 1e5 buffer.
class TransitionRing {
 public:
  TransitionRing() = default;
  TransitionRing(int capacity, int obs_dim, int action_width) : obs_dim_(obs_dim), action_width_(action_width) {
    if (capacity <= 0 || obs_dim <= 0 || action_width <= 0) {
      throw ConfigError("replay_buffer: capacity " + std::to_string(capacity) + ", obs_dim " +
                        std::to_string(obs_dim) + " and action width " + std::to_string(action_width) +
                        " must be > 0");
    }
    data_.resize(record_size(), capacity);
  }

  int capacity() const { return static_cast<int>(data_.cols()); }
  int obs_dim() const { return obs_dim_; }
  int action_width() const { return action_width_; }
  int size() const { return size_; }
  int64_t added() const { return added_; }

  // Overwrites the oldest transition once full.
  void add(const float* obs, const float* action, float reward, const float* next_obs, bool done) {
    auto record = data_.col(next_);
    record.segment(0, obs_dim_) = Eigen::Map<const Eigen::VectorXf>(obs, obs_dim_);
    record.segment(obs_dim_, obs_dim_) = Eigen::Map<const Eigen::VectorXf>(next_obs, obs_dim_);
    record.segment(action_at_, action_width_) = Eigen::Map<const Eigen::VectorXf>(action, action_width_);
    record(reward_at()) = reward;
    record(reward_at() + 1) = done ? 1.0f : 0.0f;
    next_ = (next_ + 1) % capacity();
    if (size_ < capacity()) ++size_;
    ++added_;
  }

  // A uniformly drawn stored transition (with replacement, as SB3 and CleanRL sample).
  // Precondition: size() > 0.
  auto draw(Rng& rng) const { return data_.col(static_cast<Eigen::Index>(uniform_index(rng, size_))); }
  auto slot(int i) const { return data_.col(i); }

  Eigen::Index obs_at() const { return 0; }
  Eigen::Index next_obs_at() const { return obs_dim_; }
  Eigen::Index action_at() const { return action_at_; }
  Eigen::Index reward_at() const { return action_at_ + action_width_; }
  Eigen::Index done_at() const { return reward_at() + 1; }

  // The records are a JSON binary value: the run directory stores them in the checkpoint's sidecar
  // (host/run/run_dir.hpp), not as text. Checkpoints written before the sidecar hold them as base64.
  nlohmann::json to_json(const std::string& layout) const {
    const auto* first = reinterpret_cast<const uint8_t*>(data_.data());
    return {{"capacity", capacity()}, {"obs_dim", obs_dim_}, {"action_width", action_width_}, {"size", size_},
            {"next", next_}, {"added", added_}, {"layout", layout},
            {"records", nlohmann::json::binary(std::vector<uint8_t>(first, first + record_bytes(size_)))}};
  }

  // The ring must already have the capacity, obs_dim and action width recorded in j.
  void restore(const nlohmann::json& j) {
    try {
      if (j.at("capacity").get<int>() != capacity() || j.at("obs_dim").get<int>() != obs_dim_ ||
          j.at("action_width").get<int>() != action_width_) {
        throw ConfigError("checkpoint.replay: capacity/obs_dim/action_width " + j.at("capacity").dump() + "/" +
                          j.at("obs_dim").dump() + "/" + j.at("action_width").dump() + " do not match this run's " +
                          std::to_string(capacity()) + "/" + std::to_string(obs_dim_) + "/" +
                          std::to_string(action_width_));
      }
      const int n = j.at("size").get<int>();
      const int next = j.at("next").get<int>();
      if (n < 0 || n > capacity() || next < 0 || next >= capacity()) {
        throw ConfigError("checkpoint.replay.size: " + std::to_string(n) + " is out of range");
      }
      const auto& records = j.at("records");
      if (records.is_string()) {
        base64_to_floats(records.get<std::string>(), data_.data(), record_bytes(n) / sizeof(float),
                         "checkpoint.replay.records");
      } else {
        const auto& bytes = records.get_binary();
        if (bytes.size() != record_bytes(n)) {
          throw ConfigError("checkpoint.replay.records: " + std::to_string(bytes.size()) + " bytes, expected " +
                            std::to_string(record_bytes(n)) + " for " + std::to_string(n) + " transitions");
        }
        std::memcpy(data_.data(), bytes.data(), bytes.size());
      }
      size_ = n;
      next_ = next;
      added_ = j.at("added").get<int64_t>();
    } catch (const nlohmann::json::exception& e) {
      throw ConfigError(std::string("checkpoint.replay: malformed: ") + e.what());
    }
  }

 private:
  Eigen::Index record_size() const { return action_at_ + action_width_ + 2; }
  size_t record_bytes(int transitions) const {
    return static_cast<size_t>(record_size()) * static_cast<size_t>(transitions) * sizeof(float);
  }

  Eigen::MatrixXf data_;
  int obs_dim_ = 0;
  int action_width_ = 0;
  Eigen::Index action_at_ = 2 * Eigen::Index{obs_dim_};
  int size_ = 0;
  int next_ = 0;  // slot the next add() writes
  int64_t added_ = 0;
};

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
  ReplayBuffer(int capacity, int obs_dim) : ring_(capacity, obs_dim, 1) {}

  int capacity() const { return ring_.capacity(); }
  int obs_dim() const { return ring_.obs_dim(); }
  int size() const { return ring_.size(); }
  int64_t added() const { return ring_.added(); }

  // Overwrites the oldest transition once full. obs/next_obs must hold obs_dim() values.
  void add(const float* obs, int action, float reward, const float* next_obs, bool done) {
    const float stored = static_cast<float>(action);  // exact for any action index below 2^24
    ring_.add(obs, &stored, reward, next_obs, done);
  }
  void add(const std::vector<float>& obs, int action, float reward, const std::vector<float>& next_obs, bool done) {
    if (static_cast<int>(obs.size()) != obs_dim() || static_cast<int>(next_obs.size()) != obs_dim()) {
      throw ConfigError("replay_buffer: observation of " + std::to_string(obs.size()) + " values, expected " +
                        std::to_string(obs_dim()));
    }
    add(obs.data(), action, reward, next_obs.data(), done);
  }

  // Fills all of out. Precondition: size() > 0 and out.obs has obs_dim() rows.
  void sample(Rng& rng, ReplayBatch& out) const {
    const int d = obs_dim();
    for (int b = 0; b < out.size(); ++b) {
      const auto record = ring_.draw(rng);
      out.obs.col(b) = record.segment(ring_.obs_at(), d);
      out.next_obs.col(b) = record.segment(ring_.next_obs_at(), d);
      out.actions(b) = static_cast<int>(record(ring_.action_at()));
      out.rewards(b) = record(ring_.reward_at());
      out.dones(b) = record(ring_.done_at());
    }
  }

  // The transition in ring slot `slot` (not age order), for tests and inspection.
  int action_at(int slot) const { return static_cast<int>(ring_.slot(slot)(ring_.action_at())); }
  float reward_at(int slot) const { return ring_.slot(slot)(ring_.reward_at()); }

  nlohmann::json to_json() const {
    return ring_.to_json("obs,next_obs,action,reward,done per transition, float32 little-endian");
  }
  // The buffer must already have the capacity and obs_dim recorded in j.
  void restore(const nlohmann::json& j) { ring_.restore(j); }

 private:
  TransitionRing ring_;
};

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
  VectorReplayBuffer(int capacity, int obs_dim, int action_dim) : ring_(capacity, obs_dim, action_dim) {}

  int capacity() const { return ring_.capacity(); }
  int obs_dim() const { return ring_.obs_dim(); }
  int action_dim() const { return ring_.action_width(); }
  int size() const { return ring_.size(); }
  int64_t added() const { return ring_.added(); }

  void add(const std::vector<float>& obs, const std::vector<float>& action, float reward,
           const std::vector<float>& next_obs, bool done) {
    if (static_cast<int>(obs.size()) != obs_dim() || static_cast<int>(next_obs.size()) != obs_dim() ||
        static_cast<int>(action.size()) != action_dim()) {
      throw ConfigError("replay_buffer: transition of " + std::to_string(obs.size()) + "/" +
                        std::to_string(action.size()) + " values, expected obs_dim " + std::to_string(obs_dim()) +
                        " / action_dim " + std::to_string(action_dim()));
    }
    ring_.add(obs.data(), action.data(), reward, next_obs.data(), done);
  }

  // Uniform with replacement, like ReplayBuffer::sample. Precondition: size() > 0.
  void sample(Rng& rng, VectorReplayBatch& out) const {
    for (int b = 0; b < out.size(); ++b) {
      const auto record = ring_.draw(rng);
      out.obs.col(b) = record.segment(ring_.obs_at(), obs_dim());
      out.next_obs.col(b) = record.segment(ring_.next_obs_at(), obs_dim());
      out.actions.col(b) = record.segment(ring_.action_at(), action_dim());
      out.rewards(b) = record(ring_.reward_at());
      out.dones(b) = record(ring_.done_at());
    }
  }

  nlohmann::json to_json() const {
    return ring_.to_json("obs,next_obs,action[action_dim],reward,done per transition, float32 little-endian");
  }
  void restore(const nlohmann::json& j) { ring_.restore(j); }

 private:
  TransitionRing ring_;
};

}  // namespace gaitlab::host
