#pragma once
// A simulated line that delays each direction by a one-way latency the test can change at any
// moment, and loses whole frames the test picks, so a latency step or a lost frame happens exactly
// where the test says.
#include <chrono>
#include <deque>
#include <string>
#include <vector>
#include <functional>
#include <memory>
#include <mutex>

#include "common/frame.hpp"
#include "host/link/clock.hpp"
#include "host/link/transport.hpp"

namespace gaitlab::test {

struct LinkFaults {
  // Returns true to lose the frame. Called under LinkFaults::mutex.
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

// What sits at the far end of a SimWire, run at the wire's simulated times.
class SimDevice {
 public:
  virtual ~SimDevice() = default;
  virtual void receive(const uint8_t* data, size_t len, host::Clock::time_point now) = 0;
  // Called at each simulated millisecond the host waits through (and again when bytes came).
  virtual void tick(host::Clock::time_point now) = 0;
};

// A serial line in simulated time between the session and a SimDevice, with the faults above: the
// session's transport reads run the device millisecond by millisecond on `clock` until its bytes
// come or the read times out, so every test on it is deterministic and never waits for time.
class SimWire {
 public:
  SimWire(host::SimClock& clock, std::shared_ptr<LinkFaults> faults, std::string name = "sim board");
  void attach(SimDevice& device) { device_ = &device; }
  // The device's bytes for the host; they leave after the faults' delay.
  void to_host(const uint8_t* data, size_t len);
  // A transport on this wire; throws LinkError while it is unplugged.
  std::unique_ptr<host::Transport> open();
  // The port vanishes: the open transport's reads and writes throw "port gone", as a USB adapter
  // pulled out does; bytes in flight are lost.
  void unplug();
  host::SimClock& clock() { return clock_; }
  // Hands the device what is due now (what a session that is gone wrote last, say).
  void deliver() { deliver_to_device(); }

 private:
  class Port;
  struct Chunk {
    host::Clock::time_point due;
    std::vector<uint8_t> bytes;
  };
  // Cuts a byte stream into wire frames, asks the rule about each and stamps the kept ones with the
  // time they may leave. Due times never go backwards, so a shorter delay cannot reorder bytes.
  class Splitter {
   public:
    void push(const uint8_t* data, size_t len, LinkFaults& faults, bool to_board, host::Clock::time_point now,
              std::deque<Chunk>& out);

   private:
    proto::FrameReceiver probe_;
    std::vector<uint8_t> partial_;
    host::Clock::time_point last_due_{};
  };
  void host_write(const uint8_t* data, size_t len);
  size_t host_read(uint8_t* buf, size_t cap, std::chrono::milliseconds timeout);
  void deliver_to_device();

  host::SimClock& clock_;
  std::shared_ptr<LinkFaults> faults_;
  std::string name_;
  SimDevice* device_ = nullptr;
  int generation_ = 0;  // of the plugged-in port; an older Port is gone
  bool plugged_ = true;
  std::deque<Chunk> to_device_;
  std::deque<Chunk> to_host_;
  Splitter device_bound_;
  Splitter host_bound_;
};

// A rule that loses the first `n` frames of `type` that match `also` (all when empty).
LinkFaults::Rule lose_first(proto::MsgType type, int n,
                            std::function<bool(const proto::Frame&)> also = nullptr);

}  // namespace gaitlab::test
