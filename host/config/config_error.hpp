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

// At most `max` characters of a bad input, for a message: a 50 MB config must not come back whole
// on the terminal.
inline std::string excerpt(const std::string& text, size_t max = 80) {
  if (text.size() <= max) return text;
  return text.substr(0, max) + "... (" + std::to_string(text.size()) + " characters)";
}

// "a, b, c": the known names an error message lists beside the bad one.
inline std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

}  // namespace gaitlab::host
