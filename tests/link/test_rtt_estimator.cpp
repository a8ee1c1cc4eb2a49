#include "host/link/rtt_estimator.hpp"

#include <catch2/catch.hpp>

using gaitlab::host::backoff_wait;
using gaitlab::host::RttEstimator;
using std::chrono::milliseconds;

TEST_CASE("without a measured round trip the timeout is the configured floor", "[link][rtt]") {
  const RttEstimator rtt;
  CHECK_FALSE(rtt.known());
  CHECK(rtt.timeout(milliseconds(200)) == milliseconds(200));
}

TEST_CASE("the first round trip gives three times itself, never below the floor", "[link][rtt]") {
  RttEstimator rtt;
  rtt.add(400.0);
  CHECK(rtt.timeout(milliseconds(200)) == milliseconds(1200));
  RttEstimator fast;
  fast.add(5.0);
  CHECK(fast.timeout(milliseconds(200)) == milliseconds(200));
}

TEST_CASE("steady round trips tighten the timeout towards the round trip", "[link][rtt]") {
  RttEstimator rtt;
  for (int i = 0; i < 60; ++i) rtt.add(800.0);
  CHECK(rtt.srtt_ms() == Approx(800.0));
  CHECK(rtt.timeout(milliseconds(200)) >= milliseconds(800));
  CHECK(rtt.timeout(milliseconds(200)) <= milliseconds(810));
}

TEST_CASE("a latency step is learned within a few samples", "[link][rtt]") {
  RttEstimator rtt;
  for (int i = 0; i < 20; ++i) rtt.add(5.0);
  for (int i = 0; i < 3; ++i) rtt.add(800.0);
  CHECK(rtt.timeout(milliseconds(200)) > milliseconds(800));
}

TEST_CASE("a negative or NaN sample is ignored", "[link][rtt]") {
  RttEstimator rtt;
  rtt.add(-1.0);
  rtt.add(std::nan(""));
  CHECK_FALSE(rtt.known());
}

TEST_CASE("the first four copies wait alike, then the wait doubles up to the cap, and a base above the cap is kept", "[link][rtt]") {
  const milliseconds base(200), cap(1000);
  CHECK(backoff_wait(0, base, cap) == milliseconds(200));
  CHECK(backoff_wait(3, base, cap) == milliseconds(200));  // random losses: the first four wait alike
  CHECK(backoff_wait(4, base, cap) == milliseconds(400));
  CHECK(backoff_wait(5, base, cap) == milliseconds(800));
  CHECK(backoff_wait(6, base, cap) == milliseconds(1000));
  CHECK(backoff_wait(50, base, cap) == milliseconds(1000));
  CHECK(backoff_wait(2, milliseconds(2400), cap) == milliseconds(2400));
}
