#pragma once
// The client side of docs/brat.md "The I2C socket", for tests and tools (brat-node keeps its own copy
// in firmware/pi so that it does not depend on sim/). Each call is one blocking transaction with a
// deadline; a single-threaded caller that also runs the server passes a pump to drive it meanwhile.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace gaitlab::sim {

class I2cSocketClient {
 public:
  I2cSocketClient() = default;
  ~I2cSocketClient();
  I2cSocketClient(const I2cSocketClient&) = delete;
  I2cSocketClient& operator=(const I2cSocketClient&) = delete;

  bool connect(const std::string& path);
  void close();
  bool connected() const { return fd_ >= 0; }

  // True when the device ACKed (and, for read, all len bytes arrived). len must be 1..32. A NACK
  // keeps the connection; a malformed reply, a timeout or a closed socket closes it.
  bool write(uint8_t address, uint8_t reg, const uint8_t* data, size_t len);
  bool read(uint8_t address, uint8_t reg, uint8_t* out, size_t len);

  // Status byte of the last transaction (0 ACK, 1 NACK, 2 malformed), -1 when none arrived.
  int last_status() const { return last_status_; }

  void set_timeout_ms(int timeout_ms) { timeout_ms_ = timeout_ms; }
  // Called repeatedly while waiting for a reply (e.g. [&] { server.poll(); } in a test).
  void set_pump(std::function<void()> pump) { pump_ = std::move(pump); }

 private:
  bool send_all(const uint8_t* data, size_t len);
  bool receive_exact(uint8_t* out, size_t len);
  bool transact(const uint8_t* request, size_t request_len, uint8_t* out, size_t out_len);

  int fd_ = -1;
  int last_status_ = -1;
  int timeout_ms_ = 1000;
  std::function<void()> pump_;
};

}  // namespace gaitlab::sim
