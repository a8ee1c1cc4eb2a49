#pragma once
// docs/brat.md "The I2C socket": a unix stream socket that serves I2C transactions to register-file
// devices, so the real brat-node binary (its socket I2cBus backend) reads the emulated MPU6050 the
// way it reads the real one over /dev/i2c-1. One client at a time; the emulator's loop calls poll().
// A second client's connect() succeeds (the kernel queues it in the listen backlog) but it is not
// accepted, and its requests are not answered, until the first client disconnects.
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace gaitlab::sim {

// A device on the emulated bus: one transaction at a time, the register pointer first.
class I2cDevice {
 public:
  virtual ~I2cDevice() = default;
  virtual void write(uint8_t reg, const uint8_t* data, size_t len) = 0;
  virtual void read(uint8_t reg, uint8_t* out, size_t len) = 0;
};

class I2cSocketServer {
 public:
  // Binds and listens on path (an old socket file there is replaced); throws std::runtime_error
  // naming the path when it cannot.
  explicit I2cSocketServer(std::string path);
  ~I2cSocketServer();  // closes and unlinks the socket file
  I2cSocketServer(const I2cSocketServer&) = delete;
  I2cSocketServer& operator=(const I2cSocketServer&) = delete;

  void attach(uint8_t address, I2cDevice& device);  // 7-bit address; the device outlives the server

  // Non-blocking: accepts a waiting client and answers every complete request it has sent. A
  // malformed request gets status 2 and the connection is closed (the client reconnects).
  void poll();
  bool has_client() const { return client_fd_ >= 0; }
  // Descriptors to wait on (listening socket, client if any), for the caller's poll(2).
  std::vector<int> fds() const;
  const std::string& path() const { return path_; }
  uint64_t transactions() const { return transactions_; }

 private:
  static constexpr size_t kMaxTransferBytes = 32;
  static constexpr uint8_t kStatusAck = 0;
  static constexpr uint8_t kStatusNack = 1;
  static constexpr uint8_t kStatusMalformed = 2;

  void handle_client_bytes();
  // Answers the complete requests at the front of pending_; false when the client must be dropped.
  bool serve_pending();
  bool send_reply(const uint8_t* data, size_t len);
  void close_client();

  std::string path_;
  int listen_fd_ = -1;
  int client_fd_ = -1;
  std::vector<uint8_t> pending_;
  std::map<uint8_t, I2cDevice*> devices_;
  uint64_t transactions_ = 0;
};

}  // namespace gaitlab::sim
