#pragma once
// The one error a learner's configuration can raise; hostd's CLI prints what() as is, so the message
// must name the key and the offending value ("dqn.temperature: -3 is not > 0").
#include <stdexcept>
#include <string>
#include <vector>

namespace gaitlab::host {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "a, b, c": the known names an error message lists beside the bad one.
inline std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace gaitlab::host
