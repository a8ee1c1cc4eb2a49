#pragma once
// A scripted board, written with common/frame.hpp only, so the session is tested against the wire
// format and not itself.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/frame.hpp"

namespace gaitlab::test {

enum class HelloReply { Capabilities, WrongNonce, VersionNack, Silent, Ack };
enum class ConfigSetReply { ConfigValue, Ack };

struct BoardScript {
  bool heartbeats = true;
  std::chrono::milliseconds heartbeat_period{50};
  uint16_t heartbeat_timeout_ms = 250;
  HelloReply hello = HelloReply::Capabilities;
  bool garbage_before_sample = false;
  bool stale_sample_first = false;  // a sample for another command_seq before the right one
  uint8_t nack_version = 2;
  uint32_t nack_schema = 0x12345678u;
  ConfigSetReply config_set = ConfigSetReply::ConfigValue;
  // A board with a shared secret: its HEARTBEATs carry a challenge, changed after each HELLO it
  // answers, and a HELLO whose auth does not answer it is refused (the session, if any, goes on).
  std::string secret;
  // Another host owns the board: a HELLO without kHelloTakeOver gets NACK in_use naming it.
  uint32_t owner_addr = 0;
  uint16_t owner_port = 0;
};

// The board's logic alone: it reads the host's bytes, answers through `send`, and beats on tick(),
// at the times its driver gives (a SimWire's simulated clock, or FdBoard's wall clock).
class FakeBoard {
 public:
  using TimePoint = std::chrono::steady_clock::time_point;
  using Send = std::function<void(const uint8_t*, size_t)>;

  FakeBoard(const BoardScript& script, Send send);

  void receive(const uint8_t* data, size_t len, TimePoint now);
  void tick(TimePoint now);  // heartbeats; the longest gap between the host's frames

  void send_fault(gaitlab::proto::FaultCode code);
  // The board's session ends as its watchdog would end it (uptime goes on), or as a reset does
  // (uptime starts again from 0); either way its heartbeats say no_session until the next HELLO.
  void end_session(bool restart);

  struct CommandSeen {
    uint8_t seq;
    uint8_t flags;
    int hellos_before;  // HELLOs the board had received when the command came
    TimePoint at;
  };
  std::vector<CommandSeen> commands_seen() const;
  std::vector<TimePoint> host_heartbeat_times() const;
  TimePoint last_heartbeat_at() const { return last_heartbeat_at_; }  // the board's own

  std::atomic<bool> mute_heartbeats{false};  // a board that hangs but keeps its port open

  std::atomic<int> hellos{0};
  std::atomic<int> commands{0};
  std::atomic<int> moves{0};              // commands executed (a retransmit of the last one is not)
  std::atomic<int> duplicates_answered{0};  // retransmits answered with a fresh sample
  std::atomic<int> refused_hellos{0};
  std::atomic<int> host_heartbeats{0};
  std::atomic<int> estops{0};
  std::atomic<int> clear_estops{0};
  // Longest silence from the host since the first HELLO was answered, in ms.
  std::atomic<long long> longest_host_gap_ms{0};

 private:
  void handle(const gaitlab::proto::Frame& frame, TimePoint now);
  template <typename T> void send(const T& msg);

  BoardScript script_;
  Send send_;
  gaitlab::proto::FrameReceiver rx_;
  gaitlab::proto::FrameWriter tx_;
  bool started_ = false;
  bool session_ = false;
  TimePoint now_{};
  TimePoint start_{};
  TimePoint next_heartbeat_{};
  TimePoint last_heartbeat_at_{};
  uint32_t challenge_ = 0x1234abcdu;
  bool executed_any_ = false;
  uint8_t last_executed_seq_ = 0;
  int16_t positions_[gaitlab::proto::kMaxJoints] = {};
  mutable std::mutex seen_mutex_;
  std::vector<CommandSeen> seen_;
  std::vector<TimePoint> heartbeat_times_;
  TimePoint last_host_frame_{};
  uint32_t sample_counter_ = 0;
};

// A FakeBoard on the far end of a real descriptor (a pty master or an accepted socket), on its own
// thread and the wall clock: for the tests of the real ports and of the session's reader thread.
class FdBoard {
 public:
  FdBoard(int fd, bool is_socket, const BoardScript& script);
  ~FdBoard();
  FdBoard(const FdBoard&) = delete;
  FdBoard& operator=(const FdBoard&) = delete;
  FakeBoard& board() { return board_; }
  // Under the board thread's lock.
  void send_fault(gaitlab::proto::FaultCode code);

 private:
  void run();
  void send_bytes(const uint8_t* data, size_t len);

  int fd_;
  bool is_socket_;
  std::mutex mutex_;
  FakeBoard board_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace gaitlab::test
