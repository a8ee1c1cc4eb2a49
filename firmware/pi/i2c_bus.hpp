#pragma once
// I2C register transactions (docs/brat.md, "The I2C socket"): a write is the register byte then the
// data; a read is a combined write-register-then-read. Backends: the kernel's i2c-dev and the
// emulator's unix socket. A false return is a NACK or a broken bus; drivers decide what it means.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace gaitlab::pi {

// The socket protocol's limit on one transaction; i2c-dev follows it too so both behave alike.
constexpr size_t kMaxI2cTransfer = 32;

class I2cBus {
 public:
  virtual ~I2cBus() = default;
  [[nodiscard]] virtual bool write(uint8_t addr, uint8_t reg, const uint8_t* data, size_t len) = 0;
  [[nodiscard]] virtual bool read(uint8_t addr, uint8_t reg, uint8_t* out, size_t len) = 0;
};

// /dev/i2c-N through ioctl(I2C_RDWR): the read is one combined transaction with a repeated start.
class I2cDevBus final : public I2cBus {
 public:
  explicit I2cDevBus(const std::string& path);  // throws std::runtime_error naming the path
  ~I2cDevBus() override;
  I2cDevBus(const I2cDevBus&) = delete;
  I2cDevBus& operator=(const I2cDevBus&) = delete;
  bool write(uint8_t addr, uint8_t reg, const uint8_t* data, size_t len) override;
  bool read(uint8_t addr, uint8_t reg, uint8_t* out, size_t len) override;

 private:
  int fd_ = -1;
};

// "unix:PATH": one request, one reply, over a unix stream socket. Connects on first use and again
// after any failure, so an emulator restarted under us is picked up at the next transaction.
class I2cSocketBus final : public I2cBus {
 public:
  static constexpr std::chrono::milliseconds kDefaultTimeout{50};
  explicit I2cSocketBus(std::string path, std::chrono::milliseconds timeout = kDefaultTimeout);
  ~I2cSocketBus() override;
  I2cSocketBus(const I2cSocketBus&) = delete;
  I2cSocketBus& operator=(const I2cSocketBus&) = delete;
  bool write(uint8_t addr, uint8_t reg, const uint8_t* data, size_t len) override;
  bool read(uint8_t addr, uint8_t reg, uint8_t* out, size_t len) override;
  bool connected() const { return fd_ >= 0; }

 private:
  bool ensure_connected();
  void disconnect();
  bool transact(const uint8_t* request, size_t len, uint8_t* reply, size_t reply_len);

  std::string path_;
  std::chrono::milliseconds timeout_;
  int fd_ = -1;
};

// "unix:PATH" -> I2cSocketBus, anything else -> I2cDevBus. Throws std::runtime_error.
std::unique_ptr<I2cBus> open_i2c_bus(const std::string& spec);

}  // namespace gaitlab::pi
