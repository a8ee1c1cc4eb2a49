#include <catch2/catch.hpp>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "firmware/pi/fakes/fake_i2c_bus.hpp"
#include "firmware/pi/i2c_bus.hpp"
#include "firmware/pi/mpu6050.hpp"

using namespace gaitlab::pi;

TEST_CASE("mpu6050 start-up wakes it at 2 g with the 44 Hz filter", "[pi][mpu6050]") {
  FakeI2cBus bus;
  Mpu6050 imu(bus);
  REQUIRE(imu.init() == Mpu6050Status::Ok);
  CHECK(imu.ready());
  const std::vector<std::pair<uint8_t, uint8_t>> expected = {
      {0x6B, 0x00}, {0x1C, 0x00}, {0x1A, 0x03}, {0x19, 0x04}};
  CHECK(bus.writes == expected);
}

TEST_CASE("mpu6050 with the wrong WHO_AM_I is missing", "[pi][mpu6050]") {
  FakeI2cBus bus(0x70);  // an MPU6500 or something else at 0x68
  Mpu6050 imu(bus);
  CHECK(imu.init() == Mpu6050Status::Missing);
  CHECK(imu.last_who_am_i() == 0x70);
  CHECK(bus.writes.empty());
  int16_t raw[3];
  CHECK_FALSE(imu.read_accel(raw));
}

TEST_CASE("mpu6050 that NACKs is missing and its samples fail", "[pi][mpu6050]") {
  FakeI2cBus bus;
  bus.nack = true;
  Mpu6050 imu(bus);
  CHECK(imu.init() == Mpu6050Status::Missing);
  CHECK(imu.last_who_am_i() == 0);
  bus.nack = false;
  REQUIRE(imu.init() == Mpu6050Status::Ok);
  bus.nack = true;
  int16_t raw[3];
  CHECK_FALSE(imu.read_accel(raw));
}

TEST_CASE("mpu6050 sample is one 14-byte burst decoded big-endian", "[pi][mpu6050]") {
  FakeI2cBus bus;
  Mpu6050 imu(bus);
  REQUIRE(imu.init() == Mpu6050Status::Ok);
  const uint8_t data[6] = {0x12, 0x34, 0xFF, 0x38, 0x40, 0x00};  // 0x1234, -200, 16384
  std::memcpy(&bus.regs[mpu6050::kRegAccelXoutH], data, sizeof data);
  int16_t raw[3] = {};
  REQUIRE(imu.read_accel(raw));
  CHECK(bus.last_read_len == 14);
  CHECK(raw[0] == 0x1234);
  CHECK(raw[1] == -200);
  CHECK(raw[2] == 16384);
}

namespace {

// One-shot server for the socket protocol of docs/brat.md: serves `replies` in order to whatever
// requests arrive, recording the request bytes.
class SocketServer {
 public:
  explicit SocketServer(std::string path) : path_(std::move(path)) {
    ::unlink(path_.c_str());
    fd_ = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un sa{};
    sa.sun_family = AF_UNIX;
    std::strncpy(sa.sun_path, path_.c_str(), sizeof sa.sun_path - 1);
    REQUIRE(::bind(fd_, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0);
    REQUIRE(::listen(fd_, 1) == 0);
  }
  ~SocketServer() {
    if (thread_.joinable()) thread_.join();
    ::close(fd_);
    ::unlink(path_.c_str());
  }
  // Accepts one client, reads `request_len` bytes, answers `reply`, then closes the connection.
  void serve_once(size_t request_len, std::vector<uint8_t> reply) {
    thread_ = std::thread([this, request_len, reply] {
      const int c = ::accept(fd_, nullptr, nullptr);
      if (c < 0) return;
      std::vector<uint8_t> req(request_len);
      size_t got = 0;
      while (got < request_len) {
        const ssize_t n = ::recv(c, req.data() + got, request_len - got, 0);
        if (n <= 0) break;
        got += static_cast<size_t>(n);
      }
      request = req;
      (void)::send(c, reply.data(), reply.size(), MSG_NOSIGNAL);
      ::close(c);
    });
  }
  void join() { thread_.join(); }
  std::vector<uint8_t> request;

 private:
  std::string path_;
  int fd_ = -1;
  std::thread thread_;
};

std::string socket_path(const char* name) {
  return "/tmp/gaitlab-test-pi-" + std::to_string(::getpid()) + "-" + name;
}

}  // namespace

TEST_CASE("i2c socket read sends R addr reg n and returns the data after status 0", "[pi][i2c]") {
  SocketServer server(socket_path("read"));
  server.serve_once(4, {0, 0xAB, 0xCD});
  I2cSocketBus bus(socket_path("read"), std::chrono::milliseconds(2000));
  uint8_t out[2] = {};
  REQUIRE(bus.read(0x68, 0x3B, out, 2));
  server.join();
  CHECK(server.request == std::vector<uint8_t>{'R', 0x68, 0x3B, 2});
  CHECK(out[0] == 0xAB);
  CHECK(out[1] == 0xCD);
}

TEST_CASE("i2c socket NACK fails the transaction, a dead socket fails and reconnects", "[pi][i2c]") {
  const std::string path = socket_path("nack");
  {
    SocketServer server(path);
    server.serve_once(5, {1});
    I2cSocketBus bus(path, std::chrono::milliseconds(2000));
    const uint8_t v = 0;
    CHECK_FALSE(bus.write(0x69, 0x6B, &v, 1));
    server.join();
    CHECK(server.request == std::vector<uint8_t>{'W', 0x69, 0x6B, 1, 0});
    // The server closed the connection: the next transaction fails instead of hanging.
    CHECK_FALSE(bus.write(0x69, 0x6B, &v, 1));
    CHECK_FALSE(bus.connected());
  }
  I2cSocketBus nobody(path, std::chrono::milliseconds(50));
  uint8_t out = 0;
  CHECK_FALSE(nobody.read(0x68, 0x75, &out, 1));
}

TEST_CASE("open_i2c_bus picks the socket backend for unix: and names a missing device", "[pi][i2c]") {
  CHECK(dynamic_cast<I2cSocketBus*>(open_i2c_bus("unix:/tmp/nowhere").get()) != nullptr);
  CHECK_THROWS_WITH(open_i2c_bus("/dev/i2c-does-not-exist"), Catch::Contains("/dev/i2c-does-not-exist"));
}
