#pragma once
// A transport between the session and a real one that delays each direction by a one-way latency
// the test can change at any moment, and loses whole frames the test picks, so a latency step or a
// lost frame happens exactly where the test says (a random fault would make the test flaky).
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>

#include "common/frame.hpp"
#include "host/link/transport.hpp"

namespace gaitlab::test {

struct LinkFaults {
  // Returns true to lose the frame. Called on the transport's threads, under LinkFaults::mutex.
  using Rule = std::function<bool(const proto::Frame&)>;

  void set_delay(std::chrono::milliseconds one_way) {
    std::lock_guard<std::mutex> lock(mutex);
    delay = one_way;
  }
  void drop_to_board(Rule r) {
    std::lock_guard<std::mutex> lock(mutex);
    to_board = std::move(r);
  }
  void drop_to_host(Rule r) {
    std::lock_guard<std::mutex> lock(mutex);
    to_host = std::move(r);
  }

  // Returns true to deliver the frame twice (a relay that duplicates).
  void duplicate_to_host(Rule r) {
    std::lock_guard<std::mutex> lock(mutex);
    twice_to_host = std::move(r);
  }

  std::mutex mutex;
  std::chrono::milliseconds delay{0};
  Rule to_board;
  Rule to_host;
  Rule twice_to_host;
  int dropped_to_board = 0;
  int dropped_to_host = 0;
};

// Wraps `inner`; `faults` outlives it (shared with the test).
std::unique_ptr<host::Transport> make_faulty_transport(std::unique_ptr<host::Transport> inner,
                                                       std::shared_ptr<LinkFaults> faults);

// A rule that loses the first `n` frames of `type` that match `also` (all when empty).
LinkFaults::Rule lose_first(proto::MsgType type, int n,
                            std::function<bool(const proto::Frame&)> also = nullptr);

}  // namespace gaitlab::test
