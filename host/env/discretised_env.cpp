#include "host/env/discretised_env.hpp"

#include <stdexcept>

namespace gaitlab::host {

namespace {

constexpr int kMaxActions = 4096;  // a Q-network head wider than this is not what anyone meant

}  // namespace

DiscretisedEnv::DiscretisedEnv(std::unique_ptr<Env> inner, int levels) : inner_(std::move(inner)), levels_(levels) {
  if (!inner_) throw std::invalid_argument("discretised env: no inner env");
  const EnvSpec& in = inner_->spec();
  if (in.action_dim <= 0) throw std::invalid_argument("discretised env: " + in.name + " is already discrete");
  if (levels < 2) throw std::invalid_argument("discretised env: levels " + std::to_string(levels) + " is < 2");
  long count = 1;
  for (int i = 0; i < in.action_dim; ++i) {
    count *= levels;
    if (count > kMaxActions) {
      throw std::invalid_argument("discretised env: " + std::to_string(levels) + " levels over " +
                                  std::to_string(in.action_dim) + " components is more than " +
                                  std::to_string(kMaxActions) + " actions");
    }
  }
  spec_ = in;
  spec_.action_count = static_cast<int>(count);
  spec_.action_dim = 0;
}

std::vector<float> DiscretisedEnv::action_of(int index) const {
  if (index < 0 || index >= spec_.action_count) {
    throw std::out_of_range(spec_.name + ": action " + std::to_string(index) + " is outside 0.." +
                            std::to_string(spec_.action_count - 1));
  }
  std::vector<float> action(static_cast<size_t>(inner_->spec().action_dim));
  for (float& a : action) {
    const int level = index % levels_;
    index /= levels_;
    a = -1.0f + 2.0f * static_cast<float>(level) / static_cast<float>(levels_ - 1);
  }
  return action;
}

StepResult DiscretisedEnv::step(int action) { return inner_->step(action_of(action)); }

EnvFactory discretised_factory(EnvFactory inner, int levels) {
  return [inner = std::move(inner), levels](uint64_t seed) -> std::unique_ptr<Env> {
    return std::make_unique<DiscretisedEnv>(inner(seed), levels);
  };
}

}  // namespace gaitlab::host
