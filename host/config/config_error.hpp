#pragma once
// The one error a learner's configuration can raise; hostd's CLI prints what() as is, so the message
// must name the key and the offending value ("dqn.temperature: -3 is not > 0").
#include <stdexcept>
#include <string>

namespace gaitlab::host {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace gaitlab::host
