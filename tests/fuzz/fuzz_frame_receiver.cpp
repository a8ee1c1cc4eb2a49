// Arbitrary bytes into proto::FrameReceiver (common/frame.hpp), the decoder every board and hostd
// run on untrusted input. Beyond "no crash": each delimiter settles its segment exactly once (a frame
// or one counted error, nothing for an idle line), a delivered frame is well formed, and its
// canonical encoding is accepted again as the same frame, by a fresh receiver and by this one.
#include <cstddef>
#include <cstdint>

#include "tests/fuzz/fuzz_check.hpp"
#include "tests/protocol/helpers.hpp"

namespace {

namespace proto = gaitlab::proto;
using proto::test::Bytes;

uint32_t settled(const proto::RxCounters& c) {
  return static_cast<uint32_t>(c.frames_ok) + c.crc_errors + c.cobs_errors + c.length_errors +
         c.overflows + c.unknown_types;
}

// The frame as a conforming sender of its version would put it on the wire.
Bytes canonical(const proto::Frame& f) {
  Bytes raw{f.header.version, static_cast<uint8_t>(f.header.type), f.header.seq, f.header.flags,
            f.header.len};
  raw.insert(raw.end(), f.payload, f.payload + f.header.len);
  const uint16_t crc = proto::frame_crc(raw.data(), raw.size(), f.header.type);
  raw.push_back(static_cast<uint8_t>(crc));
  raw.push_back(static_cast<uint8_t>(crc >> 8));
  return proto::test::stuff(raw);
}

void check_delivered(const proto::Frame& f) {
  GAITLAB_FUZZ_CHECK(f.header.len <= proto::kMaxPayload);
  GAITLAB_FUZZ_CHECK(proto::is_known_type(static_cast<uint8_t>(f.header.type)));
  const Bytes wire = canonical(f);
  GAITLAB_FUZZ_CHECK(wire.size() <= proto::kMaxWireFrame);
  if (f.header.version == proto::kProtocolVersion) {
    // frame.cpp's encoder writes exactly this for our own version.
    uint8_t out[proto::kMaxWireFrame];
    const size_t n = proto::encode_frame_raw(f.header.type, f.header.seq, f.header.flags,
                                             f.payload, f.header.len, out, sizeof out);
    GAITLAB_FUZZ_CHECK(n == wire.size() && Bytes(out, out + n) == wire);
  }
  proto::FrameReceiver fresh;
  const auto again = proto::test::feed(fresh, wire);
  GAITLAB_FUZZ_CHECK(again.size() == 1 && proto::test::same_frame(again[0], f));
  GAITLAB_FUZZ_CHECK(fresh.counters().bad_frames() == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  proto::FrameReceiver rx;
  size_t segment = 0;  // bytes since the last delimiter
  for (size_t i = 0; i < size; ++i) {
    const uint32_t before = settled(rx.counters());
    const uint16_t ok_before = rx.counters().frames_ok;
    const bool got = rx.push(data[i]);
    const uint32_t after = settled(rx.counters());
    if (data[i] != proto::kDelimiter) {
      GAITLAB_FUZZ_CHECK(!got && after == before);
      ++segment;
      continue;
    }
    // Inputs are far too short to saturate a counter, so every non-empty segment counts once, and
    // as a frame exactly when one was delivered.
    GAITLAB_FUZZ_CHECK(after == before + (segment == 0 ? 0 : 1));
    GAITLAB_FUZZ_CHECK(got == (rx.counters().frames_ok == ok_before + 1));
    if (got) {
      const proto::Frame copy = rx.frame();
      check_delivered(copy);
      // The receiver this frame came out of accepts its canonical form too (no state left over).
      const auto again = proto::test::feed(rx, canonical(copy));
      GAITLAB_FUZZ_CHECK(again.size() == 1 && proto::test::same_frame(again[0], copy));
    }
    segment = 0;
  }
  return 0;
}
