#pragma once
// A serial byte stream with deadlines: what the SSC-32 driver talks through. The tty backend opens
// a real port raw 8N1; tests and the self-test use an in-memory one (scripted_link.hpp).
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>

namespace gaitlab::pi {

using SteadyClock = std::chrono::steady_clock;

class ByteLink {
 public:
  virtual ~ByteLink() = default;
  // Writes every byte or fails; false when the port errors or does not drain before the deadline.
  virtual bool write_all(const uint8_t* data, size_t len, SteadyClock::time_point deadline) = 0;
  // Reads until `n` bytes arrived or the deadline passed; returns how many were read.
  virtual size_t read(uint8_t* out, size_t n, SteadyClock::time_point deadline) = 0;
  // Drops whatever was received and not read yet (a late reply to an earlier, timed-out command).
  virtual void discard_input() = 0;
};

class TtyByteLink final : public ByteLink {
 public:
  // Opens `path` raw 8N1 at `baud` (common/posix/serial_tty.hpp); throws std::runtime_error naming both.
  TtyByteLink(const std::string& path, int baud);
  ~TtyByteLink() override;
  TtyByteLink(const TtyByteLink&) = delete;
  TtyByteLink& operator=(const TtyByteLink&) = delete;

  bool write_all(const uint8_t* data, size_t len, SteadyClock::time_point deadline) override;
  size_t read(uint8_t* out, size_t n, SteadyClock::time_point deadline) override;
  void discard_input() override;
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
};

}  // namespace gaitlab::pi
