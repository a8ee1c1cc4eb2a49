#pragma once
// A minimal in-memory SSC-32 behind a ScriptedLink responder: it keeps the pulse of every channel,
// answers VER, Q ('.' or a scripted '+') and QP, and ignores the rest, as docs/brat.md describes.
// Moves complete at once; what it records is the lines, for tests to compare.
#include <array>
#include <string>

namespace gaitlab::pi {

class FakeSsc32 {
 public:
  static constexpr const char* kVersion = "SSC32-V2.50USB";

  // The responder for ScriptedLink.
  std::string operator()(const std::string& line);

  int pulse(int channel) const { return pulses_.at(static_cast<size_t>(channel)); }
  void set_pulse(int channel, int pulse_us) { pulses_.at(static_cast<size_t>(channel)) = pulse_us; }
  // How many of the next Q answer '+' before they answer '.'.
  void set_busy_polls(int n) { busy_polls_ = n; }
  int group_moves() const { return group_moves_; }

 private:
  std::array<int, 32> pulses_{};
  int busy_polls_ = 0;
  int group_moves_ = 0;
};

}  // namespace gaitlab::pi
