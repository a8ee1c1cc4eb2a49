#include "sim/faultlink/frame_tap.hpp"

#include <utility>

namespace gaitlab::faultlink {
namespace {

const char* mode_name(proto::CommandMode mode) {
  switch (mode) {
    case proto::CommandMode::RelativeSteps: return "relative_steps";
    case proto::CommandMode::AbsoluteSteps: return "absolute_steps";
    case proto::CommandMode::AbsoluteMicros: return "absolute_micros";
  }
  return "unknown";
}

}  // namespace

FrameTap::FrameTap(Direction dir, Sink trace) : dir_(dir), trace_(std::move(trace)) {}

void FrameTap::feed(const uint8_t* data, size_t len, int64_t now_us) {
  for (size_t i = 0; i < len; ++i) {
    if (rx_.push(data[i])) on_frame(rx_.frame(), now_us);
  }
}

void FrameTap::on_frame(const proto::Frame& frame, int64_t now_us) {
  ++counters_.frames;
  nlohmann::json line = {{"t_us", now_us}, {"dir", direction_name(dir_)}, {"seq", frame.header.seq}};
  if (dir_ == Direction::ToNode) {
    proto::JointCommand cmd{};
    proto::Hello hello{};
    if (proto::decode_frame(frame, cmd)) {
      ++counters_.joint_commands;
      const bool retransmit = (frame.header.flags & proto::kFlagRetransmit) != 0;
      if (retransmit) ++counters_.retransmits;
      line["type"] = "joint_command";
      line["retransmit"] = retransmit;
      line["mode"] = mode_name(cmd.mode);
      line["duration_ms"] = cmd.duration_ms;
      line["targets"] = std::vector<int>(cmd.targets, cmd.targets + std::min<size_t>(cmd.count, proto::kMaxJoints));
    } else if (proto::decode_frame(frame, hello)) {
      ++counters_.hellos;
      line["type"] = "hello";
      line["nonce"] = hello.nonce;
    } else {
      return;
    }
  } else {
    proto::SensorSample sample{};
    proto::Capabilities caps{};
    if (proto::decode_frame(frame, sample)) {
      ++counters_.samples;
      line["type"] = "sensor_sample";
      line["command_seq"] = sample.command_seq;
      line["flags"] = sample.flags;
      line["positions"] =
          std::vector<int>(sample.positions, sample.positions + std::min<size_t>(sample.joint_count, proto::kMaxJoints));
    } else if (proto::decode_frame(frame, caps)) {
      line["type"] = "capabilities";
      line["nonce_echo"] = caps.nonce_echo;
      nlohmann::json joints = nlohmann::json::array();
      for (size_t j = 0; j < std::min<size_t>(caps.joint_count, proto::kMaxJoints); ++j) {
        joints.push_back({{"min", caps.joints[j].min}, {"max", caps.joints[j].max}});
      }
      line["joints"] = joints;
    } else {
      return;
    }
  }
  if (trace_) trace_(line);
}

nlohmann::json to_json(const FrameTapCounters& c) {
  return {{"frames", c.frames},
          {"hellos", c.hellos},
          {"joint_commands", c.joint_commands},
          {"retransmits", c.retransmits},
          {"samples", c.samples}};
}

}  // namespace gaitlab::faultlink
