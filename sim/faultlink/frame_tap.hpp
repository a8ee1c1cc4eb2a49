#pragma once
// Reads one direction's bytes as their sender wrote them (before any fault) and picks out the
// frames that say what the host meant and what the node did: JOINT_COMMANDs (with the retransmit
// flag) and HELLOs one way, CAPABILITIES and SENSOR_SAMPLEs the other. The relay counts them, and
// with --trace writes each as a JSON line, which is how the tests check that a relative move ran
// once however often the cable repeated it.
#include <cstddef>
#include <cstdint>
#include <functional>

#include <nlohmann/json.hpp>

#include "common/frame.hpp"
#include "sim/faultlink/fault_schedule.hpp"

namespace gaitlab::faultlink {

struct FrameTapCounters {
  uint64_t frames = 0;
  uint64_t hellos = 0;
  uint64_t joint_commands = 0;  // retransmissions included
  uint64_t retransmits = 0;     // JOINT_COMMANDs carrying kFlagRetransmit
  uint64_t samples = 0;
};

class FrameTap {
 public:
  using Sink = std::function<void(const nlohmann::json&)>;
  // `trace` may be empty: then the tap only counts.
  FrameTap(Direction dir, Sink trace);
  void feed(const uint8_t* data, size_t len, int64_t now_us);
  const FrameTapCounters& counters() const { return counters_; }

 private:
  void on_frame(const proto::Frame& frame, int64_t now_us);

  Direction dir_;
  Sink trace_;
  proto::FrameReceiver rx_;
  FrameTapCounters counters_;
};

nlohmann::json to_json(const FrameTapCounters& c);

}  // namespace gaitlab::faultlink
