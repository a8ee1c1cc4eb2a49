#pragma once
// Byte pipes to a board: a serial port (USB adapter, pty, or a symlink to one) or a TCP socket (the
// Pi program). The session above frames, times and retries; a transport only moves bytes.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "host/link/clock.hpp"
#include "host/link/robot.hpp"

namespace gaitlab::host {

class Transport {
 public:
  virtual ~Transport() = default;
  // Writes all of `data` or throws LinkError (port gone, socket closed).
  virtual void write(const uint8_t* data, size_t len) = 0;
  // Waits up to `timeout` of clock() for bytes; returns 0 on timeout; throws LinkError when the
  // port is gone. On a lockstep clock this wait is what moves the time.
  virtual size_t read_some(uint8_t* buf, size_t cap, std::chrono::milliseconds timeout) = 0;
  // e.g. "serial /dev/ttyUSB0 @ 250000" or "tcp 192.168.1.20:5760".
  virtual std::string describe() const = 0;
  // The time the far end lives in: the wall clock for a port, a simulated one for a board
  // simulated in this process. Every transport a session re-opens must answer the same clock.
  virtual Clock& clock() { return steady_clock(); }
};

constexpr uint32_t kDefaultBaud = 250000;

// `port` is a device path or "tcp://host:port". Throws LinkError naming the port and the reason.
std::unique_ptr<Transport> open_transport(const std::string& port, uint32_t baud = kDefaultBaud);

// Raw 8N1, no flow control, `baud` set through termios2 so that 250000 works.
std::unique_ptr<Transport> open_serial(const std::string& path, uint32_t baud = kDefaultBaud);
std::unique_ptr<Transport> open_tcp(const std::string& host, uint16_t port);

}  // namespace gaitlab::host
