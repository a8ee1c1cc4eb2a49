#pragma once
// Frames on the wire: COBS(header | payload | crc16) followed by one 0x00 delimiter.
//   header = ver u8, type u8, seq u8, flags u8, len u8
//   crc16  = CRC-16/MCRF4XX seeded with crc_seed(type), over header and payload, little-endian
#include "common/cobs.hpp"
#include "common/compat.hpp"
#include "common/crc16.hpp"
#include "common/messages.hpp"
#include "common/wire.hpp"

namespace gaitlab {
namespace proto {

constexpr uint8_t kDelimiter = 0x00;
// Header flags. A JOINT_COMMAND re-sent with the seq of the command it repeats carries
// kFlagRetransmit; a node that already executed that seq answers with a fresh sample instead of
// moving again (docs/protocol.md, "Retransmission").
constexpr uint8_t kFlagRetransmit = 0x01;
constexpr size_t kHeaderSize = 5;
constexpr size_t kCrcSize = 2;
constexpr size_t kMaxFrame = kHeaderSize + kMaxPayload + kCrcSize;
// Stuffed frame plus its delimiter: the most a sender writes for one message.
constexpr size_t kMaxWireFrame = cobs_max_encoded(kMaxFrame) + 1;

struct FrameHeader {
  uint8_t version;
  MsgType type;
  uint8_t seq;
  uint8_t flags;
  uint8_t len;
};

struct Frame {
  FrameHeader header;
  uint8_t payload[kMaxPayload];
};

// Seeds the CRC with the type's schema byte (kCrcSeeds, a compile-time table), then covers header
// and payload.
uint16_t frame_crc(const uint8_t* header_and_payload, size_t len, MsgType type);

// Builds one wire frame (stuffed, delimiter included) from a raw payload. Returns its length, or 0
// when the payload is longer than kMaxPayload or `cap` is too small.
GAITLAB_NODISCARD size_t encode_frame_raw(MsgType type, uint8_t seq, uint8_t flags,
                                          const uint8_t* payload, size_t len, uint8_t* out,
                                          size_t cap);

template <typename T>
GAITLAB_NODISCARD size_t encode_frame(const T& msg, uint8_t seq, uint8_t* out, size_t cap,
                                      uint8_t flags = 0) {
  uint8_t payload[kMaxPayload];
  Writer w(payload, sizeof payload);
  encode_payload(msg, w);
  if (!w.ok()) return 0;
  return encode_frame_raw(MessageType<T>::value, seq, flags, payload, w.size(), out, cap);
}

// Decodes a received frame's payload as T; false when the type differs or the payload is malformed.
template <typename T>
GAITLAB_NODISCARD bool decode_frame(const Frame& frame, T& out) {
  if (frame.header.type != MessageType<T>::value) return false;
  Reader r(frame.payload, frame.header.len);
  return decode_payload(r, out) && r.finished_exactly();
}

// Why the receiver dropped bytes. Each counter saturates rather than wraps.
struct RxCounters {
  uint16_t frames_ok;
  uint16_t crc_errors;
  uint16_t cobs_errors;    // stuffing invalid
  uint16_t length_errors;  // shorter than a header + CRC, or len disagrees with the frame size
  uint16_t overflows;      // more bytes than any frame can have before a delimiter
  uint16_t unknown_types;

  uint16_t bad_frames() const;
};

// Frames of any protocol version are delivered (header.version says which): the node answers a
// HELLO of another version with a NACK naming both, which it could not do if they were dropped here.
//
// Byte-at-a-time receiver with a fixed buffer: the same code runs in the Mega's UART loop and on the
// host. It never hunts for a start byte and never trusts a length before the CRC has passed; after
// any error it drops everything up to the next delimiter, so the frame after a corrupt one is
// received intact. An overlong frame is dropped whole and counted, never delivered truncated.
class FrameReceiver {
 public:
  // Returns true when `byte` completed a valid frame, which frame() then holds until the next push.
  GAITLAB_NODISCARD bool push(uint8_t byte);
  const Frame& frame() const { return frame_; }
  const RxCounters& counters() const { return counters_; }

 private:
  void complete();
  static void bump(uint16_t& counter) {
    if (counter != 0xFFFF) ++counter;
  }
  uint8_t stuffed_[cobs_max_encoded(kMaxFrame)];
  size_t fill_ = 0;
  bool overflowed_ = false;
  bool ready_ = false;
  Frame frame_{};
  RxCounters counters_{};
};

// Assigns sequence numbers and encodes into a caller-owned buffer; one per sender.
class FrameWriter {
 public:
  template <typename T>
  GAITLAB_NODISCARD size_t write(const T& msg, uint8_t* out, size_t cap, uint8_t flags = 0) {
    const size_t n = encode_frame(msg, seq_, out, cap, flags);
    if (n != 0) ++seq_;
    return n;
  }
  uint8_t next_seq() const { return seq_; }

 private:
  uint8_t seq_ = 0;
};

}  // namespace proto
}  // namespace gaitlab
