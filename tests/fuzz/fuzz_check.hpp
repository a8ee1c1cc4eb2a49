#pragma once
// What every fuzz target shares: an invariant check that libFuzzer records as a crash (with the
// input that broke it), and a cursor over the input for targets that read it as a script.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

namespace gaitlab::fuzz {

[[noreturn]] inline void fail(const char* what, const char* file, int line) {
  std::fprintf(stderr, "%s:%d: invariant broken: %s\n", file, line, what);
  std::abort();
}

#define GAITLAB_FUZZ_CHECK(cond) ((cond) ? (void)0 : ::gaitlab::fuzz::fail(#cond, __FILE__, __LINE__))

// Reads the input front to back; past the end every read yields zeros, so a script simply stops.
// (FuzzedDataProvider takes integers from the back, which makes hand-written seeds unreadable.)
class Cursor {
 public:
  Cursor(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  bool done() const { return pos_ >= size_; }
  uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0; }
  uint16_t u16() { return static_cast<uint16_t>(u8() | (u8() << 8)); }
  uint32_t u32() { return u16() | (static_cast<uint32_t>(u16()) << 16); }
  // Up to `n` bytes from the input (fewer at its end); returns how many.
  size_t bytes(uint8_t* out, size_t n) {
    size_t got = 0;
    while (got < n && pos_ < size_) out[got++] = data_[pos_++];
    return got;
  }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

}  // namespace gaitlab::fuzz
