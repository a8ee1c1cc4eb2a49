#include "common/frame.hpp"

namespace gaitlab {
namespace proto {

uint16_t RxCounters::bad_frames() const {
  const uint32_t sum = static_cast<uint32_t>(crc_errors) + cobs_errors + length_errors + overflows +
                       unknown_types;
  return sum > 0xFFFF ? 0xFFFF : static_cast<uint16_t>(sum);
}

uint16_t frame_crc(const uint8_t* header_and_payload, size_t len, MsgType type) {
  const uint8_t t = static_cast<uint8_t>(type);
  const uint8_t seed = t < kMsgTypeCount ? kCrcSeeds.seed[t] : 0;  // crc_seed()'s 0 for unknowns
  const uint16_t seeded = crc16_update(kCrcInit, seed);
  return crc16(header_and_payload, len, seeded);
}

size_t encode_frame_raw(MsgType type, uint8_t seq, uint8_t flags, const uint8_t* payload,
                        size_t len, uint8_t* out, size_t cap) {
  if (len > kMaxPayload) return 0;
  uint8_t raw[kMaxFrame];
  raw[0] = kProtocolVersion;
  raw[1] = static_cast<uint8_t>(type);
  raw[2] = seq;
  raw[3] = flags;
  raw[4] = static_cast<uint8_t>(len);
  for (size_t i = 0; i < len; ++i) raw[kHeaderSize + i] = payload[i];
  const size_t body = kHeaderSize + len;
  const uint16_t crc = frame_crc(raw, body, type);
  raw[body] = static_cast<uint8_t>(crc);
  raw[body + 1] = static_cast<uint8_t>(crc >> 8);
  if (cap == 0) return 0;
  const size_t n = cobs_encode(raw, body + kCrcSize, out, cap - 1);
  if (n == 0) return 0;
  out[n] = kDelimiter;
  return n + 1;
}

bool FrameReceiver::push(uint8_t byte) {
  if (byte != kDelimiter) {
    if (fill_ < sizeof stuffed_) {
      stuffed_[fill_++] = byte;
    } else {
      overflowed_ = true;
    }
    return false;
  }
  ready_ = false;
  complete();
  fill_ = 0;
  overflowed_ = false;
  return ready_;
}

void FrameReceiver::complete() {
  if (overflowed_) {
    bump(counters_.overflows);
    return;
  }
  if (fill_ == 0) return;  // back-to-back delimiters are idle line, not an error
  uint8_t raw[kMaxFrame];
  const int n = cobs_decode(stuffed_, fill_, raw, sizeof raw);
  if (n < 0) {
    bump(counters_.cobs_errors);
    return;
  }
  const size_t size = static_cast<size_t>(n);
  if (size < kHeaderSize + kCrcSize || raw[4] > kMaxPayload ||
      size != kHeaderSize + raw[4] + kCrcSize) {
    bump(counters_.length_errors);
    return;
  }
  if (!is_known_type(raw[1])) {
    bump(counters_.unknown_types);
    return;
  }
  const MsgType type = static_cast<MsgType>(raw[1]);
  const size_t body = kHeaderSize + raw[4];
  const uint16_t got = static_cast<uint16_t>(raw[body] | (raw[body + 1] << 8));
  if (frame_crc(raw, body, type) != got) {
    bump(counters_.crc_errors);
    return;
  }
  frame_.header.version = raw[0];
  frame_.header.type = type;
  frame_.header.seq = raw[2];
  frame_.header.flags = raw[3];
  frame_.header.len = raw[4];
  for (size_t i = 0; i < raw[4]; ++i) frame_.payload[i] = raw[kHeaderSize + i];
  bump(counters_.frames_ok);
  ready_ = true;
}

}  // namespace proto
}  // namespace gaitlab
