#pragma once
// The link's round-trip time and the retransmission timeout it implies (RFC 6298's estimator).
// A fixed timeout either gives up on a slow link (Wi-Fi to a loaded Pi: 800 ms round trips) or
// waits a second for every frame a noisy serial line loses; this one follows the link.
#include <algorithm>
#include <chrono>
#include <cmath>

namespace gaitlab::host {

class RttEstimator {
 public:
  // One measured round trip. Only unambiguous ones (Karn): an answer to a request sent more than
  // once may answer any copy, and timing it from the first feeds each wait back into the next
  // estimate, which on a lossy link grows without bound.
  void add(double rtt_ms) {
    if (!(rtt_ms >= 0.0)) return;
    if (samples_ == 0) {
      srtt_ms_ = rtt_ms;
      rttvar_ms_ = rtt_ms / 2.0;
    } else {
      rttvar_ms_ = 0.75 * rttvar_ms_ + 0.25 * std::fabs(srtt_ms_ - rtt_ms);
      srtt_ms_ = 0.875 * srtt_ms_ + 0.125 * rtt_ms;
    }
    ++samples_;
  }
  bool known() const { return samples_ != 0; }
  double srtt_ms() const { return srtt_ms_; }

  // srtt + 4·rttvar (3·RTT after the first sample), never below `floor`: the wait before a copy
  // of a request is re-sent.
  std::chrono::milliseconds timeout(std::chrono::milliseconds floor) const {
    if (!known()) return floor;
    const auto rto = std::chrono::milliseconds(static_cast<long long>(std::ceil(srtt_ms_ + 4.0 * rttvar_ms_)));
    return std::max(floor, rto);
  }

 private:
  long long samples_ = 0;
  double srtt_ms_ = 0.0;
  double rttvar_ms_ = 0.0;
};

// Copies of one request that wait `base` each before the waits start to double.
inline constexpr int kFlatCopies = 4;

// The wait for copy `attempt` (0 = the first) of one request: `base` for the first kFlatCopies,
// then doubling per re-send, at most max(cap, base). A serial line loses frames at random, not from
// congestion: at 1 % byte loss half of a Mega's command/sample exchanges lose a frame, and doubling
// from the first re-send made the average command wait 0.4 s (3 commands/s). Only a link that is
// slower than we thought (a latency step) needs the longer waits, and it gets them by the fifth copy.
inline std::chrono::milliseconds backoff_wait(int attempt, std::chrono::milliseconds base,
                                              std::chrono::milliseconds cap) {
  const std::chrono::milliseconds limit = std::max(cap, base);
  std::chrono::milliseconds wait = base;
  for (int i = kFlatCopies - 1; i < attempt && wait < limit; ++i) wait *= 2;
  return std::min(wait, limit);
}

}  // namespace gaitlab::host
