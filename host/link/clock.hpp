#pragma once
// The host's one time source. The session reads time and waits only through a Clock, so the same
// session runs on the wall clock against a real board and on a simulated clock against a board
// simulated in the same process (hostd's in-process emulator, the link tests' fake boards), where
// host timers, the board's clock and its physics share one simulated time.
#include <atomic>
#include <chrono>
#include <cstdint>

namespace gaitlab::host {

class Clock {
 public:
  // Steady time points for both kinds: a simulated clock starts at the epoch.
  using duration = std::chrono::steady_clock::duration;
  using time_point = std::chrono::steady_clock::time_point;

  virtual ~Clock() = default;
  virtual time_point now() const = 0;
  // Blocks until `t` (real) or moves time there (simulated).
  virtual void sleep_until(time_point t) = 0;
  // True when time passes only while the host waits on it. Nothing of the session then runs in the
  // background: the thread that waits reads the link, sends the heartbeats and judges liveness, and
  // a transport's read_some(timeout) is the wait for input that moves the time forward (to the
  // first byte, or by the whole timeout). Between two calls into the session no time passes.
  virtual bool lockstep() const = 0;
};

// std::chrono::steady_clock. Never lockstep: time passes on its own.
Clock& steady_clock();

// Time that moves only when told to: by the simulation that owns it, by a transport's read_some
// that found no input, by sleep_until. Any thread may read it.
class SimClock final : public Clock {
 public:
  time_point now() const override { return time_point(std::chrono::nanoseconds(ns_.load())); }
  void sleep_until(time_point t) override { advance_to(t); }
  bool lockstep() const override { return true; }
  // Never backwards: a time before now() leaves the clock where it is.
  void advance_to(time_point t);
  void advance(duration d) { advance_to(now() + d); }

 private:
  std::atomic<int64_t> ns_{0};
};

// Milliseconds from `a` to `b`, for waits and messages.
inline double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace gaitlab::host
