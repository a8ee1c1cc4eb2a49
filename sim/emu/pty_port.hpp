#pragma once
// The board side of an emulated serial port: a pty whose slave is reached through a symlink, the
// way /dev/ttyACM0 reaches a real board. Shared by gaitlab-emu and gaitlab-avr-sim so both behave
// the same for hostd (raw mode, stale-backlog flush, a bounded send queue, SIGINT/SIGTERM).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/frame.hpp"

namespace gaitlab::sim {

class PtyPort {
 public:
  // Opens a raw pty and points `link_path` at its slave (a stale symlink is replaced, anything else
  // is refused). Throws std::runtime_error with the reason.
  explicit PtyPort(const std::string& link_path);
  ~PtyPort();  // removes the symlink
  PtyPort(const PtyPort&) = delete;
  PtyPort& operator=(const PtyPort&) = delete;

  const std::string& slave_name() const { return slave_name_; }
  const std::string& link_path() const { return link_path_; }
  int master_fd() const { return master_; }

  // Non-blocking: what the host wrote so far (may be none).
  size_t read(uint8_t* buf, size_t cap);
  // Queues bytes for the host and writes what the pty takes now; see flush().
  void write(const uint8_t* data, size_t len);
  // Retries the queue; drops old bytes when nobody reads, as a real board's USB bridge does.
  void flush();

 private:
  std::string link_path_;
  std::string slave_name_;
  int master_ = -1;
  int slave_ = -1;
  std::vector<uint8_t> pending_;
};

// SIGINT/SIGTERM into a pipe the main loop polls (only async-signal-safe work in the handler).
class SignalPipe {
 public:
  SignalPipe();  // installs the handlers and ignores SIGPIPE; throws std::runtime_error
  int fd() const;
  // The signal received, or 0.
  int take() const;
  static const char* name(int sig);
};

// One JSON object per line on stdout, flushed (tests and tools read it as it comes).
void print_event(const nlohmann::json& event);

double wall_now_s();  // steady clock

// The benches' own host: encodes `msg` as the next frame of `writer` and hands it to a simulated
// board (the Emulator or the AvrBoard: anything with receive_from_host).
template <typename Board, typename Message>
void send_host_frame(Board& board, const Message& msg, proto::FrameWriter& writer) {
  uint8_t buf[proto::kMaxWireFrame];
  const size_t n = writer.write(msg, buf, sizeof buf);
  board.receive_from_host(buf, n);
}

}  // namespace gaitlab::sim
