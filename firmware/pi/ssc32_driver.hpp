#pragma once
// The Lynxmotion SSC-32's ASCII command set (docs/brat.md, "The SSC-32"): group moves with T, Q for
// "still moving", QP for the current pulses, VER to prove the controller is there. Every reply is
// checked; silence or a reply that is not what the command asks for is an error, never a hang.
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "firmware/pi/byte_link.hpp"

namespace gaitlab::pi {

enum class Ssc32Status : uint8_t {
  Ok,
  WriteFailed,  // the port did not take the command
  Timeout,      // no (complete) reply within the timeout
  Malformed,    // a reply of the wrong shape: wrong length, not '.'/'+', a pulse outside 500..2500
  BadRequest,   // the caller asked for something the controller cannot do (channel > 31, no channels)
};
const char* ssc32_status_name(Ssc32Status status);

struct ChannelPulse {
  int channel;
  int pulse_us;
};

class Ssc32Driver {
 public:
  static constexpr std::chrono::milliseconds kDefaultTimeout{50};
  static constexpr size_t kMaxVersionLength = 64;

  explicit Ssc32Driver(ByteLink& link, std::chrono::milliseconds timeout = kDefaultTimeout);

  // "VER\r" -> version text ending in CR (returned without the CR).
  [[nodiscard]] Ssc32Status version(std::string& out);
  // One group move "#<ch>P<pw>...T<ms>\r"; pulses are clamped to 500..2500.
  [[nodiscard]] Ssc32Status move(const std::vector<ChannelPulse>& pulses, uint16_t duration_ms);
  // "Q\r" -> '+' while the last group move runs, '.' when it has finished.
  [[nodiscard]] Ssc32Status busy(bool& moving);
  // One "QP a QP b ...\r" line -> one byte per channel (pulse / 10). 0 means "never driven".
  [[nodiscard]] Ssc32Status read_pulses(const std::vector<int>& channels, std::vector<int>& pulses_us);
  // Commands every channel to the pulse it reads back, so the servos stay stiff where they are.
  // Channels that were never driven are left alone (commanding them would move them).
  [[nodiscard]] Ssc32Status hold(const std::vector<int>& channels);

  static std::string format_group_move(const std::vector<ChannelPulse>& pulses, uint16_t duration_ms);
  static std::string format_query_pulses(const std::vector<int>& channels);
  std::chrono::milliseconds timeout() const { return timeout_; }

 private:
  Ssc32Status send(const std::string& line);
  SteadyClock::time_point reply_deadline() const { return SteadyClock::now() + timeout_; }

  ByteLink& link_;
  std::chrono::milliseconds timeout_;
};

}  // namespace gaitlab::pi
