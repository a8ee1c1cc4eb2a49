// The I2C socket (docs/brat.md "The I2C socket") with the server driven by poll() calls in the test's
// own thread: replies are waited for with a deadline, never with a sleep.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <string>
#include <vector>

#include "sim/devices/i2c_socket_client.hpp"
#include "sim/devices/i2c_socket_server.hpp"
#include "sim/devices/mpu6050_registers.hpp"

namespace {

using gaitlab::sim::I2cSocketClient;
using gaitlab::sim::I2cSocketServer;
using gaitlab::sim::Mpu6050Registers;

constexpr uint8_t kPwrMgmt1 = 0x6B;
constexpr uint8_t kWhoAmI = 0x75;
constexpr auto kDeadline = std::chrono::seconds(2);

std::string socket_path() {
  static int counter = 0;
  return "/tmp/gaitlab_test_devices_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".sock";
}

bool file_exists(const std::string& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0;
}

// A bare client socket, so the tests control exactly which bytes go on the wire and when.
class RawClient {
 public:
  explicit RawClient(const std::string& path) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
    connected_ = fd_ >= 0 && ::connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) == 0;
  }
  ~RawClient() { close(); }
  RawClient(const RawClient&) = delete;
  RawClient& operator=(const RawClient&) = delete;

  bool connected() const { return connected_; }
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  void send(const std::vector<uint8_t>& bytes) {
    REQUIRE(::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(bytes.size()));
  }
  // Whatever the server has answered so far, without waiting; sets closed() on EOF.
  std::vector<uint8_t> take() {
    std::vector<uint8_t> out;
    uint8_t buf[64];
    for (;;) {
      const ssize_t n = ::recv(fd_, buf, sizeof(buf), MSG_DONTWAIT);
      if (n > 0) {
        out.insert(out.end(), buf, buf + n);
      } else {
        if (n == 0) closed_ = true;
        break;
      }
    }
    return out;
  }
  bool closed() const { return closed_; }

 private:
  int fd_ = -1;
  bool connected_ = false;
  bool closed_ = false;
};

// Waits (bounded) for the server's descriptors to become readable, as the emulator's loop does.
void wait_on_server(const I2cSocketServer& server) {
  std::vector<pollfd> pfds;
  for (int fd : server.fds()) pfds.push_back(pollfd{fd, POLLIN, 0});
  ::poll(pfds.data(), pfds.size(), 10);
}

// Polls the server until the client has `count` reply bytes (or the server closed it), with a deadline.
std::vector<uint8_t> await_reply(I2cSocketServer& server, RawClient& client, size_t count) {
  std::vector<uint8_t> got;
  const auto deadline = std::chrono::steady_clock::now() + kDeadline;
  while (got.size() < count && !client.closed() && std::chrono::steady_clock::now() < deadline) {
    wait_on_server(server);
    server.poll();
    const std::vector<uint8_t> more = client.take();
    got.insert(got.end(), more.begin(), more.end());
  }
  return got;
}

// Polls until the server has dropped the client (the client sees EOF), with a deadline.
bool await_close(I2cSocketServer& server, RawClient& client) {
  const auto deadline = std::chrono::steady_clock::now() + kDeadline;
  while (!client.closed() && std::chrono::steady_clock::now() < deadline) {
    wait_on_server(server);
    server.poll();
    client.take();
  }
  return client.closed();
}

}  // namespace

TEST_CASE("a client reads WHO_AM_I over the socket and gets 0x68", "[i2c_socket]") {
  Mpu6050Registers mpu;
  I2cSocketServer server(socket_path());
  server.attach(Mpu6050Registers::kAddress, mpu);
  I2cSocketClient client;
  client.set_pump([&] { server.poll(); });
  REQUIRE(client.connect(server.path()));
  uint8_t who = 0;
  REQUIRE(client.read(0x68, kWhoAmI, &who, 1));
  CHECK(who == 0x68);
  CHECK(client.last_status() == 0);
  CHECK(server.transactions() == 1);
}

TEST_CASE("a write over the socket wakes the device", "[i2c_socket]") {
  Mpu6050Registers mpu;
  I2cSocketServer server(socket_path());
  server.attach(Mpu6050Registers::kAddress, mpu);
  CHECK(server.fds().size() == 1);  // only the listening socket until a client is accepted
  RawClient client(server.path());
  REQUIRE(client.connected());
  REQUIRE(mpu.asleep());
  client.send({'W', 0x68, kPwrMgmt1, 1, 0x00});
  const std::vector<uint8_t> reply = await_reply(server, client, 1);
  REQUIRE(reply.size() == 1);
  CHECK(reply[0] == 0);
  CHECK_FALSE(mpu.asleep());
  CHECK(server.fds().size() == 2);

  // The woken device now reports samples through a 14-byte burst.
  mpu.set_sample({0.0, 0.0, 1.0}, {0.0, 0.0, 0.0}, 36.53);
  client.send({'R', 0x68, 0x3B, 14});
  const std::vector<uint8_t> burst = await_reply(server, client, 15);
  REQUIRE(burst.size() == 15);
  CHECK(burst[0] == 0);
  CHECK(burst[5] == 0x40);  // ACCEL_ZOUT_H of 16384
  CHECK(burst[6] == 0x00);
}

TEST_CASE("a read from an address with no device gets NACK and the connection stays usable",
          "[i2c_socket]") {
  Mpu6050Registers mpu;
  I2cSocketServer server(socket_path());
  server.attach(Mpu6050Registers::kAddress, mpu);
  I2cSocketClient client;
  client.set_pump([&] { server.poll(); });
  REQUIRE(client.connect(server.path()));
  uint8_t who = 0;
  CHECK_FALSE(client.read(0x69, kWhoAmI, &who, 1));
  CHECK(client.last_status() == 1);
  CHECK(client.connected());
  CHECK(client.read(0x68, kWhoAmI, &who, 1));
  CHECK(who == 0x68);
}

TEST_CASE("a malformed request gets status 2 and the connection is closed", "[i2c_socket]") {
  Mpu6050Registers mpu;
  I2cSocketServer server(socket_path());
  server.attach(Mpu6050Registers::kAddress, mpu);

  SECTION("unknown operation") {
    RawClient client(server.path());
    client.send({'X', 0x68, kWhoAmI, 1});
    const std::vector<uint8_t> reply = await_reply(server, client, 1);
    REQUIRE(reply.size() == 1);
    CHECK(reply[0] == 2);
    CHECK(await_close(server, client));
  }
  SECTION("length 0") {
    RawClient client(server.path());
    client.send({'R', 0x68, kWhoAmI, 0});
    const std::vector<uint8_t> reply = await_reply(server, client, 1);
    REQUIRE(reply.size() == 1);
    CHECK(reply[0] == 2);
    CHECK(await_close(server, client));
  }
  SECTION("length 33") {
    RawClient client(server.path());
    client.send({'R', 0x68, 0x00, 33});
    const std::vector<uint8_t> reply = await_reply(server, client, 1);
    REQUIRE(reply.size() == 1);
    CHECK(reply[0] == 2);
    CHECK(await_close(server, client));
  }
  CHECK(server.transactions() == 0);
  CHECK_FALSE(server.has_client());
}

TEST_CASE("a request split over two writes is answered once complete", "[i2c_socket]") {
  Mpu6050Registers mpu;
  I2cSocketServer server(socket_path());
  server.attach(Mpu6050Registers::kAddress, mpu);
  RawClient client(server.path());
  client.send({'W', 0x68});
  // The request is in the socket before poll(); a server that answered partial requests would have
  // answered by now.
  for (int i = 0; i < 5; ++i) server.poll();
  CHECK(client.take().empty());
  CHECK(mpu.asleep());
  client.send({kPwrMgmt1, 1, 0x00});
  const std::vector<uint8_t> reply = await_reply(server, client, 1);
  REQUIRE(reply.size() == 1);
  CHECK(reply[0] == 0);
  CHECK_FALSE(mpu.asleep());
}

TEST_CASE("several requests in one write are answered in order", "[i2c_socket]") {
  Mpu6050Registers mpu;
  I2cSocketServer server(socket_path());
  server.attach(Mpu6050Registers::kAddress, mpu);
  RawClient client(server.path());
  client.send({'R', 0x68, kWhoAmI, 1, 'R', 0x50, 0x00, 1, 'R', 0x68, kPwrMgmt1, 1});
  const std::vector<uint8_t> reply = await_reply(server, client, 5);
  CHECK(reply == std::vector<uint8_t>{0, 0x68, 1, 0, 0x40});
  CHECK(server.transactions() == 3);
}

TEST_CASE("a second client waits until the first disconnects", "[i2c_socket]") {
  Mpu6050Registers mpu;
  I2cSocketServer server(socket_path());
  server.attach(Mpu6050Registers::kAddress, mpu);
  RawClient first(server.path());
  first.send({'R', 0x68, kWhoAmI, 1});
  REQUIRE(await_reply(server, first, 2).size() == 2);

  RawClient second(server.path());
  REQUIRE(second.connected());
  second.send({'R', 0x68, kWhoAmI, 1});
  for (int i = 0; i < 5; ++i) server.poll();
  CHECK(second.take().empty());

  first.close();
  const std::vector<uint8_t> reply = await_reply(server, second, 2);
  CHECK(reply == std::vector<uint8_t>{0, 0x68});
}

TEST_CASE("the socket file is replaced at start and unlinked on destruction", "[i2c_socket]") {
  const std::string path = socket_path();
  {
    I2cSocketServer stale(path);
  }
  CHECK_FALSE(file_exists(path));
  {
    // Simulate a crashed earlier run: a socket file left behind with nobody listening.
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
    REQUIRE(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) == 0);
    ::close(fd);
    REQUIRE(file_exists(path));
    I2cSocketServer server(path);
    CHECK(file_exists(path));
    RawClient client(path);
    CHECK(client.connected());
  }
  CHECK_FALSE(file_exists(path));
}

TEST_CASE("a path that is a regular file or too long is refused with its name", "[i2c_socket]") {
  const std::string path = socket_path();
  const int fd = ::open(path.c_str(), O_CREAT | O_WRONLY, 0600);
  REQUIRE(fd >= 0);
  ::close(fd);
  CHECK_THROWS_WITH(I2cSocketServer(path), Catch::Contains(path));
  CHECK(file_exists(path));
  ::unlink(path.c_str());
  const std::string too_long = "/tmp/" + std::string(200, 'x');
  CHECK_THROWS_WITH(I2cSocketServer(too_long), Catch::Contains("xxxx"));
}

TEST_CASE("a client whose server has gone fails its transaction instead of hanging", "[i2c_socket]") {
  Mpu6050Registers mpu;
  I2cSocketClient client;
  client.set_timeout_ms(200);
  {
    I2cSocketServer server(socket_path());
    server.attach(Mpu6050Registers::kAddress, mpu);
    client.set_pump([&] { server.poll(); });
    REQUIRE(client.connect(server.path()));
    uint8_t who = 0;
    REQUIRE(client.read(0x68, kWhoAmI, &who, 1));
  }
  client.set_pump({});
  uint8_t who = 0;
  CHECK_FALSE(client.read(0x68, kWhoAmI, &who, 1));
  CHECK_FALSE(client.connected());
}
