// The fault model on a fake clock: times are whatever the test says, so every case is exact.
#include <catch2/catch.hpp>

#include <cstdint>
#include <numeric>
#include <vector>

#include "sim/faultlink/fault_injector.hpp"
#include "sim/faultlink/fault_schedule.hpp"

using namespace gaitlab::faultlink;

namespace {

constexpr int64_t kMs = 1000;
constexpr int64_t kS = 1000 * kMs;

FaultSchedule schedule_of(std::initializer_list<const char*> specs) {
  FaultSchedule s;
  for (const char* spec : specs) s.add(parse_fault_spec(spec));
  return s;
}

// `n` bytes 0, 1, 2... pushed one per `spacing_us` from `t0_us`, released as they fall due.
struct Delivery {
  std::vector<uint8_t> bytes;
  std::vector<int64_t> at_us;
};
Delivery stream(FaultInjector& inj, size_t n, int64_t t0_us = 0, int64_t spacing_us = 100,
                int64_t drain_until_us = 600 * kS) {
  Delivery d;
  auto take = [&](int64_t t) {
    std::vector<uint8_t> out;
    inj.release(t, out);
    for (uint8_t b : out) {
      d.bytes.push_back(b);
      d.at_us.push_back(t);
    }
  };
  for (size_t i = 0; i < n; ++i) {
    const int64_t t = t0_us + static_cast<int64_t>(i) * spacing_us;
    // The fake clock visits every instant a byte falls due, as the relay's poll timeout does.
    while (inj.next_release_us() < t) take(inj.next_release_us());
    const uint8_t b = static_cast<uint8_t>(i);
    inj.push(&b, 1, t);
    take(t);
  }
  while (inj.next_release_us() <= drain_until_us) take(inj.next_release_us());
  return d;
}

}  // namespace

TEST_CASE("a clean link delivers every byte at once and in order") {
  FaultSchedule s;
  FaultInjector inj(s, Direction::ToNode, 1);
  const Delivery d = stream(inj, 1000);
  REQUIRE(d.bytes.size() == 1000);
  for (size_t i = 0; i < d.bytes.size(); ++i) {
    CHECK(d.bytes[i] == static_cast<uint8_t>(i));
    CHECK(d.at_us[i] == static_cast<int64_t>(i) * 100);
  }
  CHECK(inj.counters().bytes_in == 1000);
  CHECK(inj.counters().bytes_out == 1000);
}

TEST_CASE("drop, flip and dup hit 1 % of 200000 bytes each, within 0.1 percentage points") {
  const FaultSchedule s = schedule_of({"0:drop=0.01", "0:flip=0.01", "0:dup=0.01"});
  FaultInjector inj(s, Direction::ToHost, 42);
  const size_t n = 200000;
  std::vector<uint8_t> zeros(n, 0);
  inj.push(zeros.data(), n, 0);
  std::vector<uint8_t> out;
  inj.release(0, out);
  const FaultCounters& c = inj.counters();
  CHECK(c.dropped == Approx(2000).margin(200));
  CHECK(c.flipped == Approx(0.99 * 2000).margin(200));
  CHECK(c.duplicated == Approx(0.99 * 2000).margin(200));
  CHECK(out.size() == n - c.dropped + c.duplicated);
  // A flip is exactly one bit: the flipped zeros are powers of two, and as many as counted (twice
  // for a flipped byte that was also duplicated).
  size_t nonzero = 0;
  for (uint8_t b : out) {
    if (b == 0) continue;
    ++nonzero;
    CHECK((b & (b - 1)) == 0);
  }
  CHECK(nonzero >= c.flipped);
  CHECK(nonzero <= c.flipped * 2);
}

TEST_CASE("the same seed gives the same faults and another seed different ones") {
  const FaultSchedule s = schedule_of({"0:drop=0.05", "0:flip=0.05", "0:dup=0.05"});
  FaultInjector a(s, Direction::ToNode, 7), b(s, Direction::ToNode, 7), c(s, Direction::ToNode, 8);
  FaultInjector other_way(s, Direction::ToHost, 7);
  const Delivery da = stream(a, 5000), db = stream(b, 5000), dc = stream(c, 5000), dd = stream(other_way, 5000);
  CHECK(da.bytes == db.bytes);
  CHECK(da.at_us == db.at_us);
  CHECK(da.bytes != dc.bytes);
  CHECK(da.bytes != dd.bytes);  // the two directions draw their own streams
}

TEST_CASE("a delay adds exactly its time to every byte and keeps their order") {
  const FaultSchedule s = schedule_of({"0:delay=400"});
  FaultInjector inj(s, Direction::ToNode, 1);
  const Delivery d = stream(inj, 3000, 5 * kMs, 37);
  REQUIRE(d.bytes.size() == 3000);
  for (size_t i = 0; i < d.bytes.size(); ++i) {
    CHECK(d.bytes[i] == static_cast<uint8_t>(i));
    CHECK(d.at_us[i] == 5 * kMs + static_cast<int64_t>(i) * 37 + 400 * kMs);
  }
  CHECK(inj.counters().delayed == 3000);
}

TEST_CASE("a delay in one direction leaves the other one alone") {
  const FaultSchedule s = schedule_of({"0:delay=250,dir=to-host"});
  FaultInjector to_node(s, Direction::ToNode, 1), to_host(s, Direction::ToHost, 1);
  CHECK(stream(to_node, 10).at_us.back() == 900);
  CHECK(stream(to_host, 10).at_us.back() == 900 + 250 * kMs);
}

TEST_CASE("a delay that starts mid-run applies from its start and a byte never overtakes another") {
  // 400 ms from t = 1 s, then back to none at 2 s: the bytes after 2 s queue behind the delayed ones.
  const FaultSchedule s = schedule_of({"1:delay=400,for=1"});
  FaultInjector inj(s, Direction::ToNode, 1);
  const Delivery d = stream(inj, 3000, 0, kMs);  // one byte per ms for 3 s
  REQUIRE(d.bytes.size() == 3000);
  CHECK(d.at_us[999] == 999 * kMs);                // before the step: on time
  CHECK(d.at_us[1000] == 1400 * kMs);              // the first delayed byte
  CHECK(d.at_us[1999] == 2399 * kMs);              // the last
  CHECK(d.at_us[2000] == 2399 * kMs);              // sent after the delay ended, held behind it
  CHECK(d.at_us[2999] == 2999 * kMs);              // caught up
  for (size_t i = 1; i < d.at_us.size(); ++i) CHECK(d.at_us[i] >= d.at_us[i - 1]);
  for (size_t i = 0; i < d.bytes.size(); ++i) CHECK(d.bytes[i] == static_cast<uint8_t>(i));
}

TEST_CASE("a pause holds everything and releases it all, in order, when it ends") {
  const FaultSchedule s = schedule_of({"1:pause,for=0.5"});
  FaultInjector inj(s, Direction::ToHost, 1);
  const Delivery d = stream(inj, 2000, 0, kMs);
  REQUIRE(d.bytes.size() == 2000);
  CHECK(d.at_us[999] == 999 * kMs);
  for (size_t i = 1000; i < 1500; ++i) CHECK(d.at_us[i] == 1500 * kMs);  // released at t + d, not before
  CHECK(d.at_us[1500] == 1500 * kMs);
  CHECK(d.at_us[1501] == 1501 * kMs);
  for (size_t i = 0; i < d.bytes.size(); ++i) CHECK(d.bytes[i] == static_cast<uint8_t>(i));
  CHECK(inj.counters().paused == 500);
}

TEST_CASE("a byte delayed into a pause waits for its end") {
  const FaultSchedule s = schedule_of({"0:delay=100", "1:pause,for=1"});
  FaultInjector inj(s, Direction::ToNode, 1);
  const uint8_t b = 9;
  inj.push(&b, 1, 950 * kMs);  // due at 1.05 s, inside the pause
  CHECK(inj.next_release_us() == 2 * kS);
}

TEST_CASE("an unplug loses what is sent in its window and what is still on the way") {
  const FaultSchedule s = schedule_of({"0:delay=100", "1:unplug,for=2"});
  FaultInjector inj(s, Direction::ToNode, 1);
  const Delivery d = stream(inj, 4000, 0, kMs);
  // Sent at 0.9..1 s: due after 1 s, lost on the cable; sent in [1 s, 3 s): lost; due from 3.1 s on.
  CHECK(inj.counters().unplug_lost == 2100);
  REQUIRE(d.bytes.size() == 1900);
  CHECK(d.bytes[899] == static_cast<uint8_t>(899));
  CHECK(d.at_us[899] == 999 * kMs);
  CHECK(d.bytes[900] == static_cast<uint8_t>(3000));
  CHECK(d.at_us[900] == 3100 * kMs);
}

TEST_CASE("a rate step mid-run changes only the bytes sent after it") {
  const FaultSchedule s = schedule_of({"2:drop=1"});
  FaultInjector inj(s, Direction::ToNode, 1);
  const Delivery d = stream(inj, 4000, 0, kMs);
  CHECK(d.bytes.size() == 2000);
  CHECK(inj.counters().dropped == 2000);
}

TEST_CASE("the fault that started last wins and its end restores the one before") {
  const FaultSchedule s = schedule_of({"0:delay=50", "5:delay=400,for=2"});
  CHECK(s.value_at(FaultKind::Delay, Direction::ToNode, 4999999) == 50);
  CHECK(s.value_at(FaultKind::Delay, Direction::ToNode, 5 * kS) == 400);
  CHECK(s.value_at(FaultKind::Delay, Direction::ToHost, 7 * kS - 1) == 400);
  CHECK(s.value_at(FaultKind::Delay, Direction::ToHost, 7 * kS) == 50);
  const auto tr = s.transitions(-1, 10 * kS);
  REQUIRE(tr.size() == 3);
  CHECK((tr[0].starts && tr[0].at_us == 0 && tr[1].starts && tr[1].at_us == 5 * kS));
  CHECK((!tr[2].starts && tr[2].at_us == 7 * kS));
  CHECK(s.next_transition_after(5 * kS) == 7 * kS);
  CHECK(s.next_transition_after(7 * kS) == kForever);
}

TEST_CASE("chained unplug windows count as one") {
  const FaultSchedule s = schedule_of({"1:unplug,for=1", "2:unplug,for=1", "2.5:unplug,for=1"});
  CHECK(s.window_end(FaultKind::Unplug, Direction::ToNode, 1 * kS) == 3500 * kMs);
  CHECK(s.window_end(FaultKind::Unplug, Direction::ToNode, 3500 * kMs) == -1);
  CHECK(s.window_end(FaultKind::Unplug, Direction::ToNode, 999 * kMs) == -1);
}

TEST_CASE("fault specs parse and bad ones are refused naming the bad part") {
  const Fault f = parse_fault_spec("2.5:delay=400,for=3,dir=to-node");
  CHECK(f.kind == FaultKind::Delay);
  CHECK(f.value == 400);
  CHECK(f.start_us == 2500 * kMs);
  CHECK(f.duration_us == 3 * kS);
  CHECK(f.scope == Scope::ToNode);
  CHECK(parse_fault_spec("0:drop=0.01").duration_us == kForever);
  CHECK(parse_fault_spec("10:unplug,for=3").kind == FaultKind::Unplug);

  const std::vector<std::pair<const char*, const char*>> bad = {
      {"drop=0.1", "T:KIND"},
      {"x:drop=0.1", "'x'"},
      {"-1:drop=0.1", "-1"},
      {"0:drop=1.5", "0..1"},
      {"0:drop=nan", "'nan'"},
      {"0:flip", "needs a value"},
      {"0:delay=-5", "-5"},
      {"0:delay=1e9", "0..60000"},
      {"0:pause", "needs a duration"},
      {"0:pause=3", "takes no value"},
      {"0:unplug,for=1,dir=to-node", "no direction"},
      {"0:drop=0.1,dir=sideways", "'sideways'"},
      {"0:drop=0.1,every=3", "'every=3'"},
      {"0:jitter=3", "'jitter'"},
      {"0:drop=0.1,for=0", "duration > 0"},
      {"0:drop=0.1,for=1e30", "for"},
  };
  for (const auto& [spec, mention] : bad) {
    INFO(spec);
    CHECK_THROWS_WITH(parse_fault_spec(spec), Catch::Contains(mention));
  }
}
