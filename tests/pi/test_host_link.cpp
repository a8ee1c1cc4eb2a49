#include <catch2/catch.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <vector>

#include "firmware/pi/cli_options.hpp"
#include "firmware/pi/host_link.hpp"
#include "tests/integration/test_support.hpp"

using namespace gaitlab::pi;

namespace {

// Polls the link until it has read `want` bytes or a 2 s deadline passes.
std::string read_from(HostLink& link, size_t want) {
  std::string got;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (got.size() < want && std::chrono::steady_clock::now() < deadline) {
    std::vector<pollfd> fds;
    link.add_poll_fds(fds);
    (void)::poll(fds.data(), fds.size(), 10);
    uint8_t buf[64];
    const size_t n = link.read(buf, sizeof buf);
    got.append(reinterpret_cast<char*>(buf), n);
  }
  return got;
}

}  // namespace

TEST_CASE("listen URLs parse and bad ones name the URL", "[pi][link]") {
  const ListenAddress a = parse_listen_url("tcp://0.0.0.0:5760");
  CHECK(a.host == "0.0.0.0");
  CHECK(a.port == 5760);
  CHECK_THROWS_WITH(parse_listen_url("udp://x:1"), Catch::Contains("udp://x:1"));
  CHECK_THROWS_WITH(parse_listen_url("tcp://host:99999"), Catch::Contains("99999"));
  CHECK_THROWS_WITH(parse_listen_url("tcp://host"), Catch::Contains("tcp://host"));
}

TEST_CASE("the TCP link serves one host and a new connection replaces the old", "[pi][link]") {
  std::vector<std::string> log;
  TcpHostLink link(ListenAddress{"127.0.0.1", 0}, [&](const std::string& l) { log.push_back(l); });
  REQUIRE(link.port() != 0);
  CHECK_FALSE(link.connected());

  const int first = gaitlab::test::connect_loopback(link.port());
  REQUIRE(::send(first, "hi", 2, 0) == 2);
  CHECK(read_from(link, 2) == "hi");
  CHECK(link.connected());
  const uint8_t reply[3] = {1, 2, 3};
  link.write(reply, sizeof reply);
  uint8_t in[3] = {};
  REQUIRE(::recv(first, in, sizeof in, MSG_WAITALL) == 3);
  CHECK(in[2] == 3);

  const int second = gaitlab::test::connect_loopback(link.port());
  REQUIRE(::send(second, "yo", 2, 0) == 2);
  CHECK(read_from(link, 2) == "yo");
  // The first connection was closed by the node.
  uint8_t b = 0;
  CHECK(::recv(first, &b, 1, 0) == 0);
  ::close(first);
  ::close(second);
  // The node notices the close on its next read; poll until it does (or a deadline passes).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  std::string after;
  while (link.connected() && std::chrono::steady_clock::now() < deadline) {
    uint8_t buf[8];
    after.append(reinterpret_cast<char*>(buf), link.read(buf, sizeof buf));
  }
  CHECK(after.empty());
  CHECK_FALSE(link.connected());
  REQUIRE(log.size() >= 3);
  CHECK(log[1].find("replaced") != std::string::npos);
}

TEST_CASE("the command line needs exactly one host link and names bad values", "[pi][cli]") {
  CHECK_THROWS_WITH(parse_cli({}), Catch::Contains("--link"));
  CHECK_THROWS_WITH(parse_cli({"--link", "/dev/ttyGS0", "--listen", "tcp://0.0.0.0:5760"}),
                    Catch::Contains("exclude"));
  CHECK_THROWS_WITH(parse_cli({"--link", "/dev/ttyGS0", "--ssc32-baud", "fast"}),
                    Catch::Contains("'fast'"));
  CHECK_THROWS_WITH(parse_cli({"--listen", "tcp://nohost"}), Catch::Contains("tcp://nohost"));
  CHECK_THROWS_WITH(parse_cli({"--bogus"}), Catch::Contains("--bogus"));
  CHECK_THROWS_WITH(parse_cli({"--config"}), Catch::Contains("needs a value"));
  const CliOptions o = parse_cli({"--link", "/dev/ttyGS0", "--i2c", "unix:/tmp/s", "--ssc32", "/dev/pts/3"});
  CHECK(*o.link == "/dev/ttyGS0");
  CHECK(o.link_baud == 250000);
  CHECK(*o.i2c == "unix:/tmp/s");
  CHECK(*o.ssc32_port == "/dev/pts/3");
  CHECK(parse_cli({"--self-test"}).self_test);
}
