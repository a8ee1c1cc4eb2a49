// decode_payload of every message type (common/messages.cpp) on arbitrary payloads: the first byte
// picks the type, the rest is the payload of a frame that passed its CRC. A payload that decodes
// must be the message's canonical encoding (every field fixed size, so re-encoding gives the same
// bytes back), and that encoding must travel through encode_frame and a FrameReceiver and decode to
// the same fields again.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "tests/fuzz/fuzz_check.hpp"
#include "tests/protocol/helpers.hpp"

namespace {

namespace proto = gaitlab::proto;
using proto::test::Bytes;

template <typename T>
Bytes encoded(const T& msg) {
  uint8_t buf[proto::kMaxPayload];
  proto::Writer w(buf, sizeof buf);
  proto::encode_payload(msg, w);
  GAITLAB_FUZZ_CHECK(w.ok());
  return Bytes(buf, buf + w.size());
}

template <typename T>
void check(const uint8_t* payload, size_t len, uint8_t seq) {
  proto::Frame frame{};
  frame.header = {proto::kProtocolVersion, proto::MessageType<T>::value, seq, 0,
                  static_cast<uint8_t>(len)};
  std::memcpy(frame.payload, payload, len);
  T msg{};
  if (!proto::decode_frame(frame, msg)) return;

  const Bytes bytes = encoded(msg);
  GAITLAB_FUZZ_CHECK(bytes == Bytes(payload, payload + len));

  Bytes wire(proto::kMaxWireFrame);
  wire.resize(proto::encode_frame(msg, seq, wire.data(), wire.size()));
  GAITLAB_FUZZ_CHECK(!wire.empty());
  proto::FrameReceiver rx;
  const auto frames = proto::test::feed(rx, wire);
  GAITLAB_FUZZ_CHECK(frames.size() == 1 && proto::test::same_frame(frames[0], frame));
  T again{};
  GAITLAB_FUZZ_CHECK(proto::decode_frame(frames[0], again));
  // The struct has padding and unused array tails, so fields are compared through the codec,
  // which writes each of them once.
  GAITLAB_FUZZ_CHECK(encoded(again) == bytes);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const uint8_t type = static_cast<uint8_t>(1 + data[0] % (proto::kMsgTypeCount - 1));
  const uint8_t seq = data[0];
  const uint8_t* payload = data + 1;
  const size_t len = size - 1 > proto::kMaxPayload ? proto::kMaxPayload : size - 1;
  switch (static_cast<proto::MsgType>(type)) {
    case proto::MsgType::Hello: check<proto::Hello>(payload, len, seq); break;
    case proto::MsgType::Capabilities: check<proto::Capabilities>(payload, len, seq); break;
    case proto::MsgType::Heartbeat: check<proto::Heartbeat>(payload, len, seq); break;
    case proto::MsgType::JointCommand: check<proto::JointCommand>(payload, len, seq); break;
    case proto::MsgType::SensorSample: check<proto::SensorSample>(payload, len, seq); break;
    case proto::MsgType::Ack: check<proto::Ack>(payload, len, seq); break;
    case proto::MsgType::Nack: check<proto::Nack>(payload, len, seq); break;
    case proto::MsgType::Estop: check<proto::Estop>(payload, len, seq); break;
    case proto::MsgType::ClearEstop: check<proto::ClearEstop>(payload, len, seq); break;
    case proto::MsgType::Fault: check<proto::Fault>(payload, len, seq); break;
    case proto::MsgType::ConfigSet: check<proto::ConfigSet>(payload, len, seq); break;
    case proto::MsgType::ConfigGet: check<proto::ConfigGet>(payload, len, seq); break;
    case proto::MsgType::ConfigValue: check<proto::ConfigValue>(payload, len, seq); break;
  }
  return 0;
}
