#pragma once
// The SSC-32's serial command set as a byte-level emulation (docs/brat.md "The SSC-32"): feed it
// the bytes a host writes, advance its clock, and take the bytes it answers. It owns 32 channels'
// pulse widths and moves them with the controller's group-move timing; what a channel's pulse does
// to a servo is the caller's business (the emulator hands pulses to the BRAT model).
// Beyond the documented set it accepts `STOP <ch>` (the channel holds where it is). A channel's very
// first pulse has no previous position, so it is applied at once whatever T or S say.
// Failure injection: a reply fault makes the controller answer Q, QP and VER wrongly (a noisy or
// half-broken RS-232 line), so brat-node's FAULT path can be exercised against the real bytes.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gaitlab::sim {

// How the controller spoils its answers (moves are still executed: only replies are affected).
enum class Ssc32ReplyFault : uint8_t {
  None,     // answers as the manual says
  Garbled,  // right length, impossible content: Q neither '.' nor '+', QP 0xFF (2550 us), VER not ASCII
  Short,    // too few bytes: Q nothing, QP one byte fewer than asked, VER without its CR
  Extra,    // the right answer followed by junk bytes (0xFF, 0x00)
};
const char* ssc32_reply_fault_name(Ssc32ReplyFault fault);  // "none", "garbled", "short", "extra"
std::optional<Ssc32ReplyFault> parse_ssc32_reply_fault(std::string_view name);

class Ssc32Emulator {
 public:
  static constexpr int kChannels = 32;
  static constexpr int kMinPulseUs = 500;
  static constexpr int kMaxPulseUs = 2500;

  explicit Ssc32Emulator(std::string version = "SSC32-V2.50USB");

  // Bytes from the host, in any chunking; complete lines are executed at the current time.
  void receive(const uint8_t* data, size_t len);
  // Bytes for the host (Q, QP and VER replies), in order; clears them.
  std::vector<uint8_t> take_output();
  // Moves the clock on; pulses follow their group move.
  void advance(double seconds);

  // Current pulse of a channel in us (interpolated during a move); 0 if it never had one.
  double pulse_us(int channel) const;
  bool moving() const;  // the last group move has not finished (what Q answers '+' for)

  // Applies to every reply from now on, until set back to None.
  void set_reply_fault(Ssc32ReplyFault fault) { reply_fault_ = fault; }
  Ssc32ReplyFault reply_fault() const { return reply_fault_; }
  // Replies (one per Q, QP line or VER) that went out spoiled.
  uint64_t replies_faulted() const { return replies_faulted_; }

  // Lines executed and lines ignored as unknown, for tests and the emulator's events.
  uint64_t lines_executed() const { return lines_executed_; }
  uint64_t lines_ignored() const { return lines_ignored_; }

 private:
  // Longer lines are not commands the controller knows; they are dropped at CR and counted.
  static constexpr size_t kMaxLineChars = 256;

  struct Channel {
    double from_us = 0.0;
    double to_us = 0.0;
    double start_s = 0.0;
    double duration_s = 0.0;
    bool ever_set = false;
  };
  void execute(const std::string& line);
  bool execute_move(const std::string& line);
  bool execute_query_pulse(const std::string& line);
  bool execute_stop(const std::string& line);
  double current(const Channel& c) const;
  // Queues a reply for the host, spoiled as reply_fault_ says. `ends_with_cr`: VER's text answer.
  void reply(std::vector<uint8_t> answer, bool ends_with_cr);

  std::string version_;
  std::string line_;
  bool line_overflow_ = false;
  std::vector<uint8_t> out_;
  std::array<Channel, kChannels> channels_{};
  double now_s_ = 0.0;
  double group_end_s_ = 0.0;
  uint64_t lines_executed_ = 0;
  uint64_t lines_ignored_ = 0;
  Ssc32ReplyFault reply_fault_ = Ssc32ReplyFault::None;
  uint64_t replies_faulted_ = 0;
};

}  // namespace gaitlab::sim
