#include <catch2/catch.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <string>
#include <vector>

#include "common/frame.hpp"
#include "common/hmac_sha256.hpp"
#include "firmware/pi/cli_options.hpp"
#include "firmware/pi/host_link.hpp"
#include "firmware/pi/secret_file.hpp"
#include "firmware/pi/tcp_host_link.hpp"
#include "tests/integration/test_support.hpp"

using namespace gaitlab;
using namespace gaitlab::pi;

namespace {

// A host's end of one TCP connection to the link under test, in the same thread: the test pumps
// the link between the client's sends and reads.
class Client {
 public:
  explicit Client(uint16_t port) : fd_(gaitlab::test::connect_loopback(port)) {}
  ~Client() { close(); }
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  uint16_t local_port() const {
    sockaddr_in a{};
    socklen_t len = sizeof a;
    getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    return ntohs(a.sin_port);
  }
  template <typename T>
  std::vector<uint8_t> send(const T& msg) {
    std::vector<uint8_t> wire(proto::kMaxWireFrame);
    wire.resize(tx_.write(msg, wire.data(), wire.size()));
    send_raw(wire);
    return wire;
  }
  void send_raw(const std::vector<uint8_t>& bytes) {
    REQUIRE(::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(bytes.size()));
  }
  // Reads what has arrived without blocking; notes the node's close.
  void drain() {
    uint8_t buf[256];
    for (;;) {
      const ssize_t n = ::recv(fd_, buf, sizeof buf, MSG_DONTWAIT);
      if (n == 0) eof_ = true;
      if (n <= 0) return;
      for (ssize_t i = 0; i < n; ++i) {
        if (rx_.push(buf[i])) frames_.push_back(rx_.frame());
      }
    }
  }
  // The latest frame of type T received so far.
  template <typename T>
  bool got(T& out) {
    drain();
    bool found = false;
    for (const proto::Frame& f : frames_) found = proto::decode_frame(f, out) || found;
    return found;
  }
  bool eof() {
    drain();
    return eof_;
  }
  size_t frame_count() {
    drain();
    return frames_.size();
  }

 private:
  int fd_;
  proto::FrameWriter tx_;
  proto::FrameReceiver rx_;
  std::vector<proto::Frame> frames_;
  bool eof_ = false;
};

// One main-loop pass of the link (what brat-node's loop does, without a node); what the link
// hands the node is appended to to_node.
void pass(TcpHostLink& link, std::vector<uint8_t>& to_node) {
  std::vector<pollfd> fds;
  link.add_poll_fds(fds);
  (void)::poll(fds.data(), fds.size(), 5);
  uint8_t buf[64];
  for (size_t n; (n = link.read(buf, sizeof buf)) > 0;) to_node.insert(to_node.end(), buf, buf + n);
}

// Passes until pred holds or 2 s pass.
template <typename Pred>
bool pump_until(TcpHostLink& link, std::vector<uint8_t>& to_node, Pred pred) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    pass(link, to_node);
  }
  return true;
}

proto::Hello hello(uint32_t nonce, uint8_t flags = 0) {
  return proto::Hello{proto::kProtocolVersion, proto::kSchemaHash, nonce, flags, {}};
}

// The client's HELLO makes it the owner; the node is then told whether it is in a session.
void make_owner(TcpHostLink& link, std::vector<uint8_t>& to_node, Client& client, bool in_session) {
  (void)client.send(hello(1));
  REQUIRE(pump_until(link, to_node, [&] { return link.connected(); }));
  link.set_node_in_session(in_session);
  to_node.clear();
}

proto::Heartbeat node_heartbeat() {
  proto::Heartbeat hb{};
  hb.state = proto::NodeState::Ready;
  hb.uptime_ms = 1234;
  return hb;
}

// What the node writes to the link: one of its own frames.
void node_writes(TcpHostLink& link, proto::FrameWriter& node_tx, const proto::Heartbeat& hb) {
  uint8_t buf[proto::kMaxWireFrame];
  const size_t n = node_tx.write(hb, buf, sizeof buf);
  link.write(buf, n);
}

struct Logged {
  std::vector<std::string> lines;
  TcpHostLink::LogSink sink() {
    return [this](const std::string& l) { lines.push_back(l); };
  }
  bool has(const std::string& text) const {
    for (const std::string& l : lines) {
      if (l.find(text) != std::string::npos) return true;
    }
    return false;
  }
};

}  // namespace

TEST_CASE("listen URLs parse and bad ones name the URL", "[pi][link]") {
  const ListenAddress a = parse_listen_url("tcp://0.0.0.0:5760");
  CHECK(a.host == "0.0.0.0");
  CHECK(a.port == 5760);
  CHECK_THROWS_WITH(parse_listen_url("udp://x:1"), Catch::Contains("udp://x:1"));
  CHECK_THROWS_WITH(parse_listen_url("tcp://host:99999"), Catch::Contains("99999"));
  CHECK_THROWS_WITH(parse_listen_url("tcp://host"), Catch::Contains("tcp://host"));
}

TEST_CASE("the owner's whole frames reach the node and its output reaches the owner only", "[pi][link]") {
  Logged log;
  TcpHostLink link(ListenAddress{"127.0.0.1", 0}, log.sink());
  REQUIRE(link.port() != 0);
  CHECK_FALSE(link.connected());
  std::vector<uint8_t> to_node;

  Client owner(link.port());
  Client other(link.port());
  // Every connection hears a HEARTBEAT at once (its challenge; 0 here, without a secret).
  proto::Heartbeat hb{};
  REQUIRE(pump_until(link, to_node, [&] { return owner.got(hb) && other.frame_count() == 1; }));
  CHECK(hb.challenge == 0);
  CHECK(hb.state == proto::NodeState::NoSession);

  const std::vector<uint8_t> hello_wire = owner.send(hello(7));
  REQUIRE(pump_until(link, to_node, [&] { return to_node.size() >= hello_wire.size(); }));
  CHECK(to_node == hello_wire);
  CHECK(link.connected());
  link.set_node_in_session(true);

  // A command split over two sends arrives whole, once.
  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::AbsoluteMicros;
  cmd.count = 1;
  cmd.targets[0] = 1600;
  proto::FrameWriter w;
  std::vector<uint8_t> cmd_wire(proto::kMaxWireFrame);
  cmd_wire.resize(w.write(cmd, cmd_wire.data(), cmd_wire.size()));
  to_node.clear();
  owner.send_raw(std::vector<uint8_t>(cmd_wire.begin(), cmd_wire.begin() + 4));
  REQUIRE(pump_until(link, to_node, [&] { return link.connection_count() == 2; }));
  CHECK(to_node.empty());
  owner.send_raw(std::vector<uint8_t>(cmd_wire.begin() + 4, cmd_wire.end()));
  REQUIRE(pump_until(link, to_node, [&] { return to_node.size() >= cmd_wire.size(); }));
  CHECK(to_node == cmd_wire);

  // The other connection's frames are dropped and counted, not forwarded.
  to_node.clear();
  (void)other.send(cmd);
  REQUIRE(pump_until(link, to_node, [&] { return link.dropped_frames() == 1; }));
  CHECK(to_node.empty());

  // The node's output: the owner gets it as written; the other one a HEARTBEAT of its own.
  const size_t other_before = other.frame_count();
  proto::FrameWriter node_tx;
  node_writes(link, node_tx, node_heartbeat());
  proto::Heartbeat owner_hb{};
  REQUIRE(pump_until(link, to_node, [&] {
    return other.frame_count() == other_before + 1 && owner.frame_count() == 2;
  }));
  proto::Heartbeat other_hb{};
  REQUIRE(owner.got(owner_hb));
  REQUIRE(other.got(other_hb));
  CHECK(owner_hb.state == proto::NodeState::Ready);
  CHECK(other_hb.state == proto::NodeState::NoSession);  // it has no session
  CHECK(other_hb.uptime_ms == 1234);
  CHECK(owner.frame_count() == 2);
}

TEST_CASE("a second client's HELLO during a live session gets in_use naming the owner, and is closed",
          "[pi][link]") {
  Logged log;
  TcpHostLink link(ListenAddress{"127.0.0.1", 0}, log.sink());
  std::vector<uint8_t> to_node;
  Client owner(link.port());
  make_owner(link, to_node, owner, true);

  Client second(link.port());
  (void)second.send(hello(2));
  proto::Nack nack{};
  REQUIRE(pump_until(link, to_node, [&] { return second.got(nack); }));
  CHECK(nack.status == proto::Status::InUse);
  CHECK(nack.ref_type == proto::MsgType::Hello);
  CHECK(nack.owner_addr == 0x7F000001u);
  CHECK(nack.owner_port == owner.local_port());
  REQUIRE(pump_until(link, to_node, [&] { return second.eof(); }));
  CHECK(to_node.empty());
  CHECK(link.connected());
  CHECK_FALSE(owner.eof());
  CHECK(log.has("the robot is in use by 127.0.0.1:" + std::to_string(owner.local_port())));
}

TEST_CASE("when the node's session has ended another client's HELLO makes it the owner", "[pi][link]") {
  Logged log;
  TcpHostLink link(ListenAddress{"127.0.0.1", 0}, log.sink());
  std::vector<uint8_t> to_node;
  Client first(link.port());
  make_owner(link, to_node, first, false);
  Client second(link.port());
  const std::vector<uint8_t> hello_wire = second.send(hello(2));
  REQUIRE(pump_until(link, to_node, [&] { return to_node.size() >= hello_wire.size(); }));
  CHECK(to_node == hello_wire);
  REQUIRE(pump_until(link, to_node, [&] { return first.eof(); }));
  CHECK(log.has("whose session had ended"));
}

TEST_CASE("a take-over closes the old owner, drops its unread frames and hands the node the new HELLO",
          "[pi][link]") {
  Logged log;
  TcpHostLink link(ListenAddress{"127.0.0.1", 0}, log.sink());
  std::vector<uint8_t> to_node;
  Client old_owner(link.port());
  make_owner(link, to_node, old_owner, true);

  Client taker(link.port());
  const std::vector<uint8_t> hello_wire = taker.send(hello(2, proto::kHelloTakeOver));
  REQUIRE(pump_until(link, to_node, [&] { return to_node.size() >= hello_wire.size(); }));
  CHECK(to_node == hello_wire);
  REQUIRE(pump_until(link, to_node, [&] { return old_owner.eof(); }));
  CHECK(log.has("session of 127.0.0.1:" + std::to_string(old_owner.local_port()) + " taken over by 127.0.0.1:" +
                std::to_string(taker.local_port())));
  // The node's output now goes to the new owner.
  proto::FrameWriter node_tx;
  node_writes(link, node_tx, node_heartbeat());
  proto::Heartbeat hb{};
  REQUIRE(pump_until(link, to_node, [&] { return taker.got(hb) && hb.uptime_ms == 1234; }));
  CHECK(hb.state == proto::NodeState::Ready);
}

TEST_CASE("a half frame from a client that left does not cost the next client its first HELLO",
          "[pi][link]") {
  TcpHostLink link(ListenAddress{"127.0.0.1", 0});
  std::vector<uint8_t> to_node;
  Client leaver(link.port());
  make_owner(link, to_node, leaver, true);
  proto::JointCommand cmd{};
  cmd.mode = proto::CommandMode::AbsoluteMicros;
  cmd.count = 1;
  proto::FrameWriter w;
  std::vector<uint8_t> half(proto::kMaxWireFrame);
  half.resize(w.write(cmd, half.data(), half.size()) / 2);
  leaver.send_raw(half);
  leaver.close();
  REQUIRE(pump_until(link, to_node, [&] { return link.connection_count() == 0; }));
  to_node.clear();

  Client next(link.port());
  const std::vector<uint8_t> hello_wire = next.send(hello(4));
  REQUIRE(pump_until(link, to_node, [&] { return to_node.size() >= hello_wire.size(); }));
  CHECK(to_node == hello_wire);
}

TEST_CASE("a silent connection that does not own the session is closed at 3000 ms and not at 2999",
          "[pi][link]") {
  uint64_t now_ms = 1000;
  TcpLinkOptions options;
  options.clock_ms = [&] { return now_ms; };
  Logged log;
  TcpHostLink link(ListenAddress{"127.0.0.1", 0}, log.sink(), options);
  std::vector<uint8_t> to_node;
  Client owner(link.port());
  make_owner(link, to_node, owner, false);
  Client idle(link.port());
  REQUIRE(pump_until(link, to_node, [&] { return link.connection_count() == 2 && idle.frame_count() == 1; }));
  now_ms += TcpHostLink::kIdleCloseMs - 1;
  pass(link, to_node);
  CHECK(link.connection_count() == 2);
  now_ms += 1;
  REQUIRE(pump_until(link, to_node, [&] { return idle.eof(); }));
  CHECK(link.connection_count() == 1);
  CHECK(link.connected());  // the owner is never closed for silence: its session's watchdog is the node's
  CHECK(log.has("no valid frame for 3000 ms"));
}

TEST_CASE("a client that connects again and again cannot hold more than kMaxConnections open",
          "[pi][link]") {
  TcpHostLink link(ListenAddress{"127.0.0.1", 0});
  std::vector<uint8_t> to_node;
  Client owner(link.port());
  make_owner(link, to_node, owner, false);
  std::vector<std::unique_ptr<Client>> flood;
  for (size_t i = 0; i < 2 * TcpHostLink::kMaxConnections; ++i) {
    flood.push_back(std::make_unique<Client>(link.port()));
    REQUIRE(pump_until(link, to_node, [&] { return flood.back()->frame_count() >= 1; }));
    CHECK(link.connection_count() <= TcpHostLink::kMaxConnections);
  }
  CHECK(link.connected());
  CHECK(flood.front()->eof());
}

TEST_CASE("with a secret, a HELLO's auth must answer its own connection's challenge", "[pi][link]") {
  const std::string secret = "correct horse";
  uint32_t next_challenge = 0x1000;
  TcpLinkOptions options;
  options.secret = secret;
  options.random32 = [&] { return next_challenge++; };
  Logged log;
  TcpHostLink link(ListenAddress{"127.0.0.1", 0}, log.sink(), options);
  std::vector<uint8_t> to_node;
  const auto* key = reinterpret_cast<const uint8_t*>(secret.data());

  SECTION("a missing or wrong auth gets unauthorized and reaches nobody") {
    Client none(link.port());
    (void)none.send(hello(5));
    proto::Nack nack{};
    REQUIRE(pump_until(link, to_node, [&] { return none.got(nack); }));
    CHECK(nack.status == proto::Status::Unauthorized);
    CHECK(log.has("no auth"));

    Client wrong(link.port());
    proto::Heartbeat hb{};
    REQUIRE(pump_until(link, to_node, [&] { return wrong.got(hb); }));
    CHECK(hb.challenge == 0x1001);
    proto::Hello h = hello(6);
    // The answer to another connection's challenge.
    hello_auth(key, secret.size(), 0x1000, 6, h.auth);
    (void)wrong.send(h);
    nack = {};
    REQUIRE(pump_until(link, to_node, [&] { return wrong.got(nack); }));
    CHECK(nack.status == proto::Status::Unauthorized);
    CHECK(log.has("refused HELLO from 127.0.0.1:" + std::to_string(wrong.local_port()) + ": wrong auth"));
    CHECK(to_node.empty());
    CHECK_FALSE(link.connected());
  }
  SECTION("the right auth makes the owner, and the node's HEARTBEATs carry its challenge") {
    Client good(link.port());
    proto::Heartbeat hb{};
    REQUIRE(pump_until(link, to_node, [&] { return good.got(hb); }));
    proto::Hello h = hello(9);
    hello_auth(key, secret.size(), hb.challenge, 9, h.auth);
    const std::vector<uint8_t> wire = good.send(h);
    REQUIRE(pump_until(link, to_node, [&] { return to_node.size() >= wire.size(); }));
    CHECK(to_node == wire);
    CHECK(link.challenge() == hb.challenge);
    link.set_node_in_session(true);

    // A take-over needs the right auth as well.
    Client taker(link.port());
    proto::Heartbeat taker_hb{};
    REQUIRE(pump_until(link, to_node, [&] { return taker.got(taker_hb); }));
    (void)taker.send(hello(10, proto::kHelloTakeOver));
    proto::Nack nack{};
    REQUIRE(pump_until(link, to_node, [&] { return taker.got(nack); }));
    CHECK(nack.status == proto::Status::Unauthorized);
    CHECK(link.challenge() == hb.challenge);

    // The owner's own HELLO with a wrong auth is refused too, and it stays the owner.
    to_node.clear();
    (void)good.send(hello(11));
    nack = {};
    REQUIRE(pump_until(link, to_node, [&] { return good.got(nack); }));
    CHECK(nack.status == proto::Status::Unauthorized);
    CHECK(to_node.empty());
    CHECK(link.connected());
    CHECK_FALSE(good.eof());
  }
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
  CHECK_THROWS_WITH(parse_cli({"--link", "/dev/ttyGS0", "--secret-file", "/etc/brat.secret"}),
                    Catch::Contains("--secret-file '/etc/brat.secret' applies to --listen only"));
  CHECK(*parse_cli({"--listen", "tcp://0.0.0.0:5760", "--secret-file", "/s"}).secret_file == "/s");
}

TEST_CASE("a bad flag value is refused naming the flag and the value", "[pi][cli]") {
  CHECK_THROWS_WITH(parse_cli({"--listen", "tcp://h:1", "--ssc32-baud", "57600"}),
                    "--ssc32-baud: '57600' is not one of 9600, 38400, 115200");
  CHECK_THROWS_WITH(parse_cli({"--link", "/dev/ttyGS0", "--link-baud", "0"}),
                    "--link-baud: '0' is not a positive integer");
  CHECK_THROWS_WITH(parse_cli({"--link", "/dev/ttyGS0", "--link-baud", "250000x"}),
                    "--link-baud: '250000x' is not a positive integer");
  CHECK_THROWS_WITH(parse_cli({"--listen", "tcp://h:99999"}), Catch::Contains("--listen") && Catch::Contains("99999"));
  CHECK_THROWS_WITH(parse_cli({"--link", "/dev/ttyGS0", "--link", "/dev/ttyGS1"}), Catch::Contains("--link"));
  CHECK_THROWS_WITH(parse_cli({"--link", "/dev/ttyGS0", "stray"}), Catch::Contains("stray"));
  const CliOptions o = parse_cli({"--listen", "tcp://h:1", "--ssc32-baud", "38400", "--link-baud=9600"});
  CHECK(*o.ssc32_baud == 38400);
  CHECK(o.link_baud == 9600);
}

TEST_CASE("--help and -h ask for the usage, which lists every flag with its default", "[pi][cli]") {
  CHECK(parse_cli({"--help"}).help);
  CHECK(parse_cli({"-h"}).help);
  CHECK(parse_cli({"--link", "/dev/ttyGS0", "--help"}).help);
  const std::string usage = usage_text();
  for (const char* flag : {"--config", "--ssc32", "--ssc32-baud", "--i2c", "--link", "--link-baud", "--listen",
                           "--secret-file", "--self-test", "--help"}) {
    CHECK_THAT(usage, Catch::Contains(std::string(flag) + " "));
  }
  CHECK_THAT(usage, Catch::Contains("250000"));
  CHECK_THAT(usage, Catch::Contains("9600, 38400, 115200"));
  CHECK_THAT(usage, Catch::Contains("2 usage"));
}

TEST_CASE("a secret file is read without its line break and refused when others may read it", "[pi][secret]") {
  const auto dir = gaitlab::test::fresh_dir("gaitlab-test-pi", "secret-file");
  const std::string path = (dir / "secret").string();
  std::ofstream(path) << "s3cret\r\n";
  ::chmod(path.c_str(), 0600);
  CHECK(read_secret_file(path) == "s3cret");
  ::chmod(path.c_str(), 0640);  // the group may read it: the owner's choice
  CHECK(read_secret_file(path) == "s3cret");
  ::chmod(path.c_str(), 0604);
  CHECK_THROWS_WITH(read_secret_file(path), Catch::Contains("'" + path + "'") && Catch::Contains("mode 0604"));
  ::chmod(path.c_str(), 0602);
  CHECK_THROWS_WITH(read_secret_file(path), Catch::Contains("writable by every user"));
  {
    std::ofstream(path, std::ios::trunc) << "\n";
  }
  ::chmod(path.c_str(), 0600);
  CHECK_THROWS_WITH(read_secret_file(path), Catch::Contains("is empty"));
  {
    std::ofstream(path, std::ios::trunc) << std::string(kMaxSecretBytes + 1, 'x');
  }
  CHECK_THROWS_WITH(read_secret_file(path), Catch::Contains("more than 1024 bytes"));
  CHECK_THROWS_WITH(read_secret_file((dir / "missing").string()), Catch::Contains("cannot read") &&
                                                                      Catch::Contains("missing"));
  CHECK_THROWS_WITH(read_secret_file(dir.string()), Catch::Contains("is not a regular file"));
}
