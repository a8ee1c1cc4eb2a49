#pragma once
// Little-endian field-by-field encoding. Never memcpy a struct onto the wire: the AVR and the host
// disagree on padding and alignment, and the byte order must not depend on the compiler.
#include "common/compat.hpp"

namespace gaitlab {
namespace proto {

class Writer {
 public:
  Writer(uint8_t* buf, size_t cap) : buf_(buf), cap_(cap) {}
  void u8(uint8_t v) { put(v); }
  void i8(int8_t v) { put(static_cast<uint8_t>(v)); }
  void u16(uint16_t v) {
    put(static_cast<uint8_t>(v));
    put(static_cast<uint8_t>(v >> 8));
  }
  void i16(int16_t v) { u16(static_cast<uint16_t>(v)); }
  void u32(uint32_t v) {
    u16(static_cast<uint16_t>(v));
    u16(static_cast<uint16_t>(v >> 16));
  }
  void i32(int32_t v) { u32(static_cast<uint32_t>(v)); }
  size_t size() const { return len_; }
  // False once anything did not fit; the written length is then meaningless.
  bool ok() const { return ok_; }

 private:
  void put(uint8_t v) {
    if (len_ < cap_) {
      buf_[len_++] = v;
    } else {
      ok_ = false;
    }
  }
  uint8_t* buf_;
  size_t cap_;
  size_t len_ = 0;
  bool ok_ = true;
};

class Reader {
 public:
  Reader(const uint8_t* buf, size_t len) : buf_(buf), len_(len) {}
  uint8_t u8() { return get(); }
  int8_t i8() { return static_cast<int8_t>(get()); }
  uint16_t u16() {
    const uint16_t lo = get();
    const uint16_t hi = get();
    return static_cast<uint16_t>(lo | (hi << 8));
  }
  int16_t i16() { return static_cast<int16_t>(u16()); }
  uint32_t u32() {
    const uint32_t lo = u16();
    const uint32_t hi = u16();
    return lo | (hi << 16);
  }
  int32_t i32() { return static_cast<int32_t>(u32()); }
  size_t remaining() const { return len_ - pos_; }
  // False once a read ran past the end; the values read are then zeros.
  bool ok() const { return ok_; }
  // A message decodes only when it consumed the payload exactly.
  bool finished_exactly() const { return ok_ && pos_ == len_; }

 private:
  uint8_t get() {
    if (pos_ < len_) return buf_[pos_++];
    ok_ = false;
    return 0;
  }
  const uint8_t* buf_;
  size_t len_;
  size_t pos_ = 0;
  bool ok_ = true;
};

}  // namespace proto
}  // namespace gaitlab
