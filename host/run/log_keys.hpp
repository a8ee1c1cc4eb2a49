#pragma once
// The keys of a log.jsonl line that RunContext writes and hostd's readers (the summary, the curve,
// compare) read: CleanRL's names where CleanRL has one, so a log reads like any CleanRL run's. The
// learners add their own metrics, CleanRL's where it has them (losses/td_loss, charts/epsilon, ...).
#include <nlohmann/json.hpp>

namespace gaitlab::host {

namespace log_key {
inline constexpr const char* kEpisodicReturn = "charts/episodic_return";
inline constexpr const char* kEpisodicLength = "charts/episodic_length";  // mean over the line's rollouts
inline constexpr const char* kSps = "charts/SPS";  // env steps per second of wall time, this process
// The return's name in logs written before CleanRL's names; a resumed older run holds both kinds.
inline constexpr const char* kEpisodicReturnBefore = "episode_return";
}  // namespace log_key

// A line's episodic return under either name, or `missing` when it has neither.
inline double logged_return(const nlohmann::json& line, double missing) {
  if (line.contains(log_key::kEpisodicReturn)) return line.value(log_key::kEpisodicReturn, missing);
  return line.value(log_key::kEpisodicReturnBefore, missing);
}

}  // namespace gaitlab::host
