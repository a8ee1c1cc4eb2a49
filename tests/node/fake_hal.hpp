#pragma once
// A board made of plain data: a clock that moves only when told, joints that travel at a fixed rate
// as time advances, an accelerometer whose reading a test sets, and byte queues both ways.
#include <algorithm>
#include <array>
#include <cstdint>
#include <deque>
#include <limits>
#include <utility>
#include <vector>

#include "firmware/core/hal.hpp"

namespace gaitlab::node::test {

class FakeHal final : public Hal {
 public:
  explicit FakeHal(uint32_t start_us = 0) : now_us_(start_us) {}

  // --- clock ---
  void advance_us(uint32_t us) {
    now_us_ += us;  // wraps like the hardware counter
    move_joints(us);
  }
  void advance_ms(uint32_t ms) { advance_us(ms * 1000u); }
  uint32_t micros() override { return now_us_; }

  // --- serial ---
  size_t serial_read(uint8_t* buf, size_t cap) override {
    largest_read_cap = std::max(largest_read_cap, cap);
    size_t n = std::min(cap, to_node.size());
    for (size_t i = 0; i < n; ++i) {
      buf[i] = to_node.front();
      to_node.pop_front();
    }
    // Then a line that never goes quiet: `endless` over and over, as a flood at line rate looks
    // to a node that reads faster than the UART fills. It does end after endless_limit bytes, so a
    // node that reads until the line is idle fails a test instead of hanging it.
    for (; n < cap && !endless.empty() && bytes_read < endless_limit; ++n) {
      buf[n] = endless[endless_pos_];
      endless_pos_ = (endless_pos_ + 1) % endless.size();
      ++bytes_read;
    }
    return n;
  }
  // A TX buffer of tx_room bytes that the line drains before the next frame (unlimited by default).
  size_t serial_tx_free() override { return tx_room; }
  size_t serial_write(const uint8_t* data, size_t len) override {
    ++serial_writes;
    from_node.insert(from_node.end(), data, data + len);
    return len;
  }
  uint16_t serial_overruns() override { return overruns; }
  uint32_t link_challenge() override { return challenge; }

  // --- joints ---
  void joints_move(const int16_t* targets, uint8_t count, uint16_t duration_ms) override {
    ++move_calls;
    last_duration_ms = duration_ms;
    for (uint8_t i = 0; i < count && i < proto::kMaxJoints; ++i) {
      target[i] = targets[i];
      budget_us_[i] = 0;
    }
  }
  bool joints_busy() override {
    for (size_t i = 0; i < proto::kMaxJoints; ++i) {
      if (position[i] != target[i]) return true;
    }
    return false;
  }
  void joints_read(int16_t* positions, uint8_t count) override {
    for (uint8_t i = 0; i < count && i < proto::kMaxJoints; ++i) positions[i] = position[i];
  }
  void joints_stop() override {
    ++stop_calls;
    target = position;
  }
  // Places a joint somewhere without a move, as if it had been left there.
  void set_position(size_t joint, int16_t units) {
    position[joint] = units;
    target[joint] = units;
    lowest[joint] = units;  // the travel history starts where the joint was placed
    highest[joint] = units;
  }

  // --- accelerometer ---
  bool accel_read(int16_t raw[3]) override {
    ++accel_reads;
    if (!accel_ok) return false;
    for (size_t i = 0; i < 3; ++i) raw[i] = accel[i];
    return true;
  }

  bool apply_config(proto::ConfigKey key, int32_t value) override {
    applied.emplace_back(key, value);
    return accept_config;
  }

  void on_event(Event event, uint16_t detail) override { events.emplace_back(event, detail); }

  size_t count_events(Event event) const {
    return static_cast<size_t>(std::count_if(events.begin(), events.end(),
                                             [event](const auto& e) { return e.first == event; }));
  }
  // Detail of the most recent `event`; -1 when it never happened.
  int32_t last_event_detail(Event event) const {
    for (auto it = events.rbegin(); it != events.rend(); ++it) {
      if (it->first == event) return it->second;
    }
    return -1;
  }

  std::deque<uint8_t> to_node;
  std::vector<uint8_t> from_node;
  size_t tx_room = std::numeric_limits<size_t>::max();
  int serial_writes = 0;
  size_t largest_read_cap = 0;
  uint16_t overruns = 0;
  uint32_t challenge = 0;
  std::vector<uint8_t> endless;
  size_t bytes_read = 0;  // from `endless`
  size_t endless_limit = 10'000'000;

  std::array<int16_t, proto::kMaxJoints> position{};
  std::array<int16_t, proto::kMaxJoints> target{};
  // Extremes every joint ever reached, to check that nothing passed a limit on the way.
  std::array<int16_t, proto::kMaxJoints> lowest{};
  std::array<int16_t, proto::kMaxJoints> highest{};
  int32_t rate_units_per_s = 1000;
  int move_calls = 0;
  int stop_calls = 0;
  uint16_t last_duration_ms = 0;

  std::array<int16_t, 3> accel{0, 0, 256};  // level, 1 g on +z at 256 LSB/g
  bool accel_ok = true;
  int accel_reads = 0;

  std::vector<std::pair<proto::ConfigKey, int32_t>> applied;
  bool accept_config = true;
  std::vector<std::pair<Event, uint16_t>> events;

 private:
  void move_joints(uint32_t us) {
    for (size_t i = 0; i < proto::kMaxJoints; ++i) {
      if (position[i] == target[i]) continue;
      budget_us_[i] += us;
      const int64_t units = budget_us_[i] * rate_units_per_s / 1000000;
      if (units == 0) continue;
      budget_us_[i] -= units * 1000000 / rate_units_per_s;
      const int64_t dist = static_cast<int64_t>(target[i]) - position[i];
      const int64_t step = std::min<int64_t>(units, dist < 0 ? -dist : dist);
      position[i] = static_cast<int16_t>(position[i] + (dist < 0 ? -step : step));
      lowest[i] = std::min(lowest[i], position[i]);
      highest[i] = std::max(highest[i], position[i]);
    }
  }

  uint32_t now_us_;
  std::array<int64_t, proto::kMaxJoints> budget_us_{};
  size_t endless_pos_ = 0;
};

}  // namespace gaitlab::node::test
