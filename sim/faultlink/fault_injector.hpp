#pragma once
// One direction of a faulty cable: bytes go in with the time they arrived and come out with the
// time the far end receives them, dropped, bit-flipped, duplicated, delayed, held by a pause or lost
// in an unplug as the schedule says. No I/O and no clock of its own: the relay feeds it the wall
// clock, the tests a fake one, and a seed makes every run of either the same.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

#include "sim/faultlink/fault_schedule.hpp"

namespace gaitlab::faultlink {

struct FaultCounters {
  uint64_t bytes_in = 0;
  uint64_t bytes_out = 0;     // duplicates included
  uint64_t dropped = 0;       // by the drop probability
  uint64_t flipped = 0;       // one bit flipped
  uint64_t duplicated = 0;    // sent twice
  uint64_t delayed = 0;       // released later than they arrived because of a delay
  uint64_t paused = 0;        // held until a pause ended
  uint64_t unplug_lost = 0;   // arrived, or were still on the way, while the cable was unplugged
};

class FaultInjector {
 public:
  // `schedule` must outlive the injector. `seed` and `dir` together pick the random stream, so
  // the two directions of one link draw independently.
  FaultInjector(const FaultSchedule& schedule, Direction dir, uint64_t seed);

  // Bytes that arrived at `now_us`; calls must come in non-decreasing time.
  void push(const uint8_t* data, size_t len, int64_t now_us);
  // Appends, in order, every byte due at or before `now_us`.
  void release(int64_t now_us, std::vector<uint8_t>& out);
  // When the next held byte is due, or kForever when none is held.
  int64_t next_release_us() const { return held_.empty() ? kForever : held_.front().due_us; }
  size_t held() const { return held_.size(); }

  const FaultCounters& counters() const { return counters_; }
  Direction direction() const { return dir_; }

 private:
  struct Held {
    int64_t due_us;
    uint8_t byte;
  };
  uint64_t next_random();
  double uniform01();  // [0, 1)

  const FaultSchedule& schedule_;
  Direction dir_;
  uint64_t rng_state_;
  int64_t last_due_us_ = 0;  // a byte never overtakes the one before it
  std::deque<Held> held_;
  FaultCounters counters_;
};

}  // namespace gaitlab::faultlink
