#pragma once
// The SSC-32's serial command set as a byte-level emulation (docs/brat.md "The SSC-32"): feed it
// the bytes a host writes, advance its clock, and take the bytes it answers. It owns 32 channels'
// pulse widths and moves them with the controller's group-move timing; what a channel's pulse does
// to a servo is the caller's business (the emulator hands pulses to the BRAT model).
// Beyond the documented set it accepts `STOP <ch>` (the channel holds where it is). A channel's very
// first pulse has no previous position, so it is applied at once whatever T or S say.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace gaitlab::sim {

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

  std::string version_;
  std::string line_;
  bool line_overflow_ = false;
  std::vector<uint8_t> out_;
  std::array<Channel, kChannels> channels_{};
  double now_s_ = 0.0;
  double group_end_s_ = 0.0;
  uint64_t lines_executed_ = 0;
  uint64_t lines_ignored_ = 0;
};

}  // namespace gaitlab::sim
