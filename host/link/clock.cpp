#include "host/link/clock.hpp"

#include <thread>

namespace gaitlab::host {
namespace {

class SteadyClock final : public Clock {
 public:
  time_point now() const override { return std::chrono::steady_clock::now(); }
  void sleep_until(time_point t) override { std::this_thread::sleep_until(t); }
  bool lockstep() const override { return false; }
};

}  // namespace

Clock& steady_clock() {
  static SteadyClock clock;
  return clock;
}

void SimClock::advance_to(time_point t) {
  const int64_t target = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  int64_t current = ns_.load();
  while (target > current && !ns_.compare_exchange_weak(current, target)) {
  }
}

}  // namespace gaitlab::host
