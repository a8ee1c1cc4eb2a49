#include "sim/faultlink/fault_injector.hpp"

#include <algorithm>
#include <cmath>

#include "common/splitmix64.hpp"

namespace gaitlab::faultlink {

FaultInjector::FaultInjector(const FaultSchedule& schedule, Direction dir, uint64_t seed)
    : schedule_(schedule), dir_(dir), rng_state_(splitmix64(seed + kSplitMix64Gamma * (static_cast<uint64_t>(dir) + 1))) {}

uint64_t FaultInjector::next_random() {
  const uint64_t v = splitmix64(rng_state_);
  rng_state_ += kSplitMix64Gamma;
  return v;
}

double FaultInjector::uniform01() { return static_cast<double>(next_random() >> 11) * (1.0 / 9007199254740992.0); }

void FaultInjector::push(const uint8_t* data, size_t len, int64_t now_us) {
  const double drop = schedule_.value_at(FaultKind::Drop, dir_, now_us);
  const double flip = schedule_.value_at(FaultKind::Flip, dir_, now_us);
  const double dup = schedule_.value_at(FaultKind::Dup, dir_, now_us);
  const double delay_ms = schedule_.value_at(FaultKind::Delay, dir_, now_us);
  const int64_t delay_us = static_cast<int64_t>(std::llround(delay_ms * 1000.0));
  const bool unplugged_now = schedule_.window_end(FaultKind::Unplug, dir_, now_us) >= 0;

  for (size_t i = 0; i < len; ++i) {
    // The same four draws for every byte whatever the rates, so one seed gives the same per-byte
    // dice under any fault mix and a rate step changes only the bytes after it.
    const double u_drop = uniform01();
    const double u_flip = uniform01();
    const uint64_t bit = next_random() % 8;
    const double u_dup = uniform01();
    ++counters_.bytes_in;
    if (unplugged_now) {
      ++counters_.unplug_lost;
      continue;
    }
    if (u_drop < drop) {
      ++counters_.dropped;
      continue;
    }
    uint8_t byte = data[i];
    if (u_flip < flip) {
      byte = static_cast<uint8_t>(byte ^ (1u << bit));
      ++counters_.flipped;
    }
    int64_t due = now_us + delay_us;
    if (delay_us > 0) ++counters_.delayed;
    // Held to the end of a pause it would be delivered in; queued behind a byte that was, it may
    // land in a later pause.
    bool was_paused = false;
    const auto hold = [&] {
      for (int64_t end; (end = schedule_.window_end(FaultKind::Pause, dir_, due)) >= 0;) {
        due = end;
        was_paused = true;
      }
    };
    hold();
    due = std::max(due, last_due_us_);
    hold();
    if (was_paused) ++counters_.paused;
    // Still on the cable when it was pulled: lost.
    if (schedule_.window_end(FaultKind::Unplug, dir_, due) >= 0) {
      ++counters_.unplug_lost;
      continue;
    }
    last_due_us_ = due;
    const int copies = u_dup < dup ? 2 : 1;
    if (copies == 2) ++counters_.duplicated;
    for (int c = 0; c < copies; ++c) held_.push_back({due, byte});
  }
}

void FaultInjector::release(int64_t now_us, std::vector<uint8_t>& out) {
  while (!held_.empty() && held_.front().due_us <= now_us) {
    out.push_back(held_.front().byte);
    held_.pop_front();
    ++counters_.bytes_out;
  }
}

}  // namespace gaitlab::faultlink
