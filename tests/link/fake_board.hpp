#pragma once
// A scripted board on the far end of a descriptor (a pty master or an accepted socket), written
// with common/frame.hpp only, so the session is tested against the wire format and not itself.
#include <atomic>
#include <chrono>
#include <cstdint>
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

class FakeBoard {
  using Clock = std::chrono::steady_clock;

 public:
  FakeBoard(int fd, bool is_socket, const BoardScript& script);
  ~FakeBoard();
  FakeBoard(const FakeBoard&) = delete;
  FakeBoard& operator=(const FakeBoard&) = delete;

  void send_fault(gaitlab::proto::FaultCode code);
  // The board's session ends as its watchdog would end it (uptime goes on), or as a reset does
  // (uptime starts again from 0); either way its heartbeats say no_session until the next HELLO.
  // Returns once the board applied it.
  void end_session(bool restart);

  struct CommandSeen {
    uint8_t seq;
    uint8_t flags;
    int hellos_before;  // HELLOs the board had received when the command came
  };
  std::vector<CommandSeen> commands_seen() const;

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
  void run();
  void handle(const gaitlab::proto::Frame& frame);
  template <typename T> void send(const T& msg);
  void send_bytes(const uint8_t* data, size_t len);

  int fd_;
  bool is_socket_;
  BoardScript script_;
  gaitlab::proto::FrameReceiver rx_;
  gaitlab::proto::FrameWriter tx_;
  std::mutex write_mutex_;
  std::atomic<bool> stop_{false};
  bool session_ = false;
  std::atomic<int> end_request_{0};  // 1 = watchdog, 2 = restart; applied by the board's thread
  Clock::time_point start_{};
  uint32_t challenge_ = 0x1234abcdu;
  bool executed_any_ = false;
  uint8_t last_executed_seq_ = 0;
  int16_t positions_[gaitlab::proto::kMaxJoints] = {};
  mutable std::mutex seen_mutex_;
  std::vector<CommandSeen> seen_;
  Clock::time_point last_host_frame_{};
  uint32_t sample_counter_ = 0;
  std::thread thread_;
};

}  // namespace gaitlab::test
