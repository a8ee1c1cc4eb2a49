#pragma once
// The host's end of the fake wire: encodes frames with common/frame.hpp into the board's RX queue
// and decodes whatever the node wrote with a FrameReceiver of its own.
#include <catch2/catch.hpp>

#include <cstdint>
#include <vector>

#include "common/frame.hpp"
#include "tests/node/fake_hal.hpp"

namespace gaitlab::node::test {

class HostPeer {
 public:
  explicit HostPeer(FakeHal& hal) : hal_(hal) {}

  // Queues one frame for the node; returns the sequence number it carries.
  template <typename T>
  uint8_t send(const T& msg) {
    uint8_t buf[proto::kMaxWireFrame];
    const uint8_t seq = writer_.next_seq();
    const size_t n = writer_.write(msg, buf, sizeof buf);
    REQUIRE(n > 0);
    hal_.to_node.insert(hal_.to_node.end(), buf, buf + n);
    return seq;
  }

  // Queues `msg` again under an earlier frame's `seq`, with header `flags` (kFlagRetransmit): what a
  // host sends when the reply to that frame did not come.
  template <typename T>
  void resend(const T& msg, uint8_t seq, uint8_t flags = proto::kFlagRetransmit) {
    uint8_t buf[proto::kMaxWireFrame];
    const size_t n = proto::encode_frame(msg, seq, buf, sizeof buf, flags);
    REQUIRE(n > 0);
    hal_.to_node.insert(hal_.to_node.end(), buf, buf + n);
  }

  // One frame's wire bytes, not queued (for FakeHal::endless).
  template <typename T>
  static std::vector<uint8_t> wire(const T& msg, uint8_t seq = 0) {
    uint8_t buf[proto::kMaxWireFrame];
    const size_t n = proto::encode_frame(msg, seq, buf, sizeof buf);
    REQUIRE(n > 0);
    return std::vector<uint8_t>(buf, buf + n);
  }

  // A frame as a host of another protocol version would build it (frame.hpp always writes ours).
  void send_with_version(uint8_t version, proto::MsgType type, uint8_t seq,
                         const std::vector<uint8_t>& payload) {
    std::vector<uint8_t> raw{version, static_cast<uint8_t>(type), seq, 0,
                             static_cast<uint8_t>(payload.size())};
    raw.insert(raw.end(), payload.begin(), payload.end());
    const uint16_t crc = proto::frame_crc(raw.data(), raw.size(), type);
    raw.push_back(static_cast<uint8_t>(crc));
    raw.push_back(static_cast<uint8_t>(crc >> 8));
    uint8_t out[proto::kMaxWireFrame];
    const size_t n = proto::cobs_encode(raw.data(), raw.size(), out, sizeof out - 1);
    REQUIRE(n > 0);
    out[n] = proto::kDelimiter;
    hal_.to_node.insert(hal_.to_node.end(), out, out + n + 1);
  }

  void send_bytes(const std::vector<uint8_t>& bytes) {
    hal_.to_node.insert(hal_.to_node.end(), bytes.begin(), bytes.end());
  }

  // Every message of type T the node sent since the last take of T, oldest first.
  template <typename T>
  std::vector<T> take() {
    pump();
    std::vector<T> out;
    std::vector<proto::Frame> rest;
    for (const proto::Frame& f : frames_) {
      if (f.header.type != proto::MessageType<T>::value) {
        rest.push_back(f);
        continue;
      }
      T msg{};
      REQUIRE(proto::decode_frame(f, msg));
      out.push_back(msg);
    }
    frames_ = rest;
    return out;
  }

  // Exactly one message of type T; fails the test otherwise.
  template <typename T>
  T take_one() {
    const std::vector<T> all = take<T>();
    REQUIRE(all.size() == 1);
    return all.front();
  }

  // Frames received but not yet taken (any type).
  size_t pending() {
    pump();
    return frames_.size();
  }
  void discard() {
    pump();
    frames_.clear();
  }
  // The node's output must always parse: anything it sends that our receiver drops is a bug.
  uint16_t node_output_errors() const { return rx_.counters().bad_frames(); }

 private:
  void pump() {
    for (uint8_t b : hal_.from_node) {
      if (rx_.push(b)) frames_.push_back(rx_.frame());
    }
    hal_.from_node.clear();
  }

  FakeHal& hal_;
  proto::FrameWriter writer_;
  proto::FrameReceiver rx_;
  std::vector<proto::Frame> frames_;
};

}  // namespace gaitlab::node::test
