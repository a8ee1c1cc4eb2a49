#pragma once
// What a faulty cable does and when: a list of faults, each with a start, a duration and the
// direction it affects. Pure data and queries, no I/O, so the injector and its tests run on any
// clock (times are microseconds since the link started).
//
// A fault spec, as `gaitlab-faultlink --at` and a --schedule file take it:
//   T:KIND[=VALUE][,for=D][,dir=to-node|to-host]
// T and D in seconds; KIND drop|flip|dup (VALUE a per-byte probability), delay (VALUE one-way ms),
// pause|unplug (no VALUE, D required). Without `for` the fault lasts to the end of the run.
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace gaitlab::faultlink {

enum class FaultKind : uint8_t { Drop, Flip, Dup, Delay, Pause, Unplug };
// The way bytes travel: host -> node or node -> host.
enum class Direction : uint8_t { ToNode, ToHost };
enum class Scope : uint8_t { Both, ToNode, ToHost };

constexpr int64_t kForever = std::numeric_limits<int64_t>::max();
// A one-way delay beyond this is a dead cable, which `unplug` says better.
constexpr double kMaxDelayMs = 60000.0;

const char* fault_name(FaultKind kind);
const char* direction_name(Direction dir);  // "to_node" / "to_host"
const char* scope_name(Scope scope);        // "both" / "to_node" / "to_host"

struct Fault {
  FaultKind kind = FaultKind::Drop;
  Scope scope = Scope::Both;
  double value = 0.0;  // probability (drop, flip, dup) or one-way ms (delay); unused otherwise
  int64_t start_us = 0;
  int64_t duration_us = kForever;

  int64_t end_us() const { return duration_us >= kForever - start_us ? kForever : start_us + duration_us; }
  bool active_at(int64_t t_us) const { return t_us >= start_us && t_us < end_us(); }
  bool applies_to(Direction dir) const;
};

// A fault starting or ending.
struct FaultTransition {
  int64_t at_us = 0;
  bool starts = false;
  size_t index = 0;  // into FaultSchedule::faults()
};

class FaultSchedule {
 public:
  // Throws std::invalid_argument naming the bad field (probability outside [0, 1], a negative
  // time, a pause without a duration...).
  void add(const Fault& fault);
  const std::vector<Fault>& faults() const { return faults_; }

  // The value of the rate-like fault (drop, flip, dup, delay) in force at `t_us`: of the active
  // ones the one that started last (a later spec wins a tie), 0 when none is active. So a base
  // rate from the flags and a step from --at compose as "from T on, this value".
  double value_at(FaultKind kind, Direction dir, int64_t t_us) const;
  // For the windows (pause, unplug): the end of the window holding `t_us` (chained and
  // overlapping windows count as one), or -1 when no window holds it.
  int64_t window_end(FaultKind kind, Direction dir, int64_t t_us) const;

  // Starts and ends in (from_us, to_us], in time order.
  std::vector<FaultTransition> transitions(int64_t from_us, int64_t to_us) const;
  // The first start or end after `t_us`, or kForever.
  int64_t next_transition_after(int64_t t_us) const;

 private:
  std::vector<Fault> faults_;
};

// Parses one spec (format above). Throws std::invalid_argument quoting the spec and the bad part.
Fault parse_fault_spec(std::string_view spec);
// One spec per line; blank lines and lines starting with '#' are skipped. Errors name FILE:LINE.
std::vector<Fault> read_schedule_file(const std::string& path);

}  // namespace gaitlab::faultlink
