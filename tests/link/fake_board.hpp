#pragma once
// A scripted board on the far end of a descriptor (a pty master or an accepted socket), written
// with common/frame.hpp only, so the session is tested against the wire format and not itself.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "common/frame.hpp"

namespace gaitlab::test {

enum class HelloReply { Capabilities, WrongNonce, VersionNack, Silent };

struct BoardScript {
  bool heartbeats = true;
  std::chrono::milliseconds heartbeat_period{50};
  uint16_t heartbeat_timeout_ms = 250;
  HelloReply hello = HelloReply::Capabilities;
  bool garbage_before_sample = false;
  bool stale_sample_first = false;  // a sample for another command_seq before the right one
  uint8_t nack_version = 2;
  uint32_t nack_schema = 0x12345678u;
};

class FakeBoard {
 public:
  FakeBoard(int fd, bool is_socket, const BoardScript& script);
  ~FakeBoard();
  FakeBoard(const FakeBoard&) = delete;
  FakeBoard& operator=(const FakeBoard&) = delete;

  void send_fault(gaitlab::proto::FaultCode code);

  std::atomic<bool> mute_heartbeats{false};  // a board that hangs but keeps its port open

  std::atomic<int> hellos{0};
  std::atomic<int> commands{0};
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
  std::chrono::steady_clock::time_point last_host_frame_{};
  uint32_t sample_counter_ = 0;
  std::thread thread_;
};

}  // namespace gaitlab::test
