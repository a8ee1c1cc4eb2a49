// The host's clocks: the simulated one moves only forward and only when told, and a session on it
// never waits for time, even over a transport with no simulation behind it.
#include <catch2/catch.hpp>
#include <chrono>

#include "host/link/clock.hpp"
#include "host/link/session.hpp"

namespace {

using namespace std::chrono_literals;
using gaitlab::host::Clock;
using gaitlab::host::SimClock;

// A line nothing answers on, and whose reads return at once without moving the clock.
class DeadLine final : public gaitlab::host::Transport {
 public:
  DeadLine(SimClock& clock, int& writes) : clock_(clock), writes_(writes) {}
  void write(const uint8_t*, size_t) override { ++writes_; }
  size_t read_some(uint8_t*, size_t, std::chrono::milliseconds) override { return 0; }
  std::string describe() const override { return "dead line"; }
  Clock& clock() override { return clock_; }

 private:
  SimClock& clock_;
  int& writes_;
};

}  // namespace

TEST_CASE("a simulated clock starts at the epoch and moves only forward, only when told", "[link][clock]") {
  SimClock clock;
  CHECK(clock.lockstep());
  CHECK(clock.now() == Clock::time_point{});
  clock.advance(25ms);
  CHECK(clock.now() == Clock::time_point(25ms));
  clock.advance_to(Clock::time_point(10ms));  // backwards: ignored
  CHECK(clock.now() == Clock::time_point(25ms));
  clock.sleep_until(Clock::time_point(1s));
  CHECK(clock.now() == Clock::time_point(1s));
}

TEST_CASE("the wall clock is the default of every transport and is not lockstep", "[link][clock]") {
  CHECK_FALSE(gaitlab::host::steady_clock().lockstep());
  const auto t0 = gaitlab::host::steady_clock().now();
  CHECK(gaitlab::host::steady_clock().now() >= t0);
}

TEST_CASE("a session on a simulated clock whose transport never moves it still times out, at the exact time",
          "[link][clock]") {
  SimClock clock;
  int writes = 0;
  gaitlab::host::SessionOptions o;
  o.first_heartbeat_wait = 300ms;
  o.hello_timeout = 150ms;
  o.hello_attempts = 2;
  CHECK_THROWS_WITH(gaitlab::host::Session::open(std::make_unique<DeadLine>(clock, writes), o),
                    Catch::Contains("no answer from dead line within 600 ms"));
  CHECK(clock.now() == Clock::time_point(600ms));
  // Two HELLOs, the heartbeats from the first HELLO on (at 300, 325, ... 600 ms: the second
  // HELLO's wait ends when the last one is due) and the ESTOP of the session's end.
  CHECK(writes == 2 + 13 + 1);
}
