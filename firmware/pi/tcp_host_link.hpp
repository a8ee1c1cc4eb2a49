#pragma once
// The TCP host link: several connections may be open, one of them owns the node's session
// (docs/brat.md, "Who drives the robot"). The link reads each connection through its own frame
// receiver and hands the node only whole valid frames of the owner, so no half frame of one client
// splices into the next one's, and the node's output goes to the owner only. Everything about
// ownership is decided here, on HELLOs:
//   - the owner's HELLO goes to the node (a fresh session, as always);
//   - another connection's HELLO, while the owner is connected and the node in a session, is
//     answered here with NACK InUse naming the owner, and that connection is closed;
//   - with kHelloTakeOver, or when there is no live owner, it makes that connection the owner: the
//     old owner's connection is closed and the node sees a new HELLO (motors stop, new session);
//   - with a shared secret, a HELLO whose auth does not answer its connection's challenge gets NACK
//     Unauthorized and reaches nobody.
// Other frames of a connection that is not the owner are dropped and counted; such a connection
// is closed when it has sent no valid frame for kIdleCloseMs, or to make room for a new one.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/frame.hpp"
#include "firmware/pi/host_link.hpp"

namespace gaitlab::pi {

struct TcpLinkOptions {
  std::string secret;                  // empty: HELLOs need no auth
  std::function<uint64_t()> clock_ms;  // default: steady_clock
  std::function<uint32_t()> random32;  // default: /dev/urandom
};

class TcpHostLink final : public HostLink {
 public:
  // Connections at once, the owner included: the oldest non-owner makes room for a new one.
  static constexpr size_t kMaxConnections = 8;
  static constexpr uint64_t kIdleCloseMs = 3000;
  // Bytes read per connection per pass: a flooding client cannot starve the owner.
  static constexpr size_t kReadBudget = 4096;

  // Throws std::runtime_error naming the address (or /dev/urandom) when it cannot start.
  TcpHostLink(const ListenAddress& address, LogSink log = {}, TcpLinkOptions options = {});
  ~TcpHostLink() override;
  TcpHostLink(const TcpHostLink&) = delete;
  TcpHostLink& operator=(const TcpHostLink&) = delete;

  void add_poll_fds(std::vector<pollfd>& fds) const override;
  size_t read(uint8_t* buf, size_t cap) override;
  void write(const uint8_t* data, size_t len) override;
  bool connected() const override { return owner_ != nullptr; }  // an owner is connected
  std::string describe() const override;
  uint32_t challenge() const override;
  void set_node_in_session(bool in_session) override { node_in_session_ = in_session; }

  uint16_t port() const { return port_; }  // the bound port (useful with port 0)
  size_t connection_count() const { return conns_.size(); }
  // Valid frames of connections that were not the owner, dropped unread.
  uint32_t dropped_frames() const { return dropped_frames_; }

 private:
  struct Connection;

  void service();
  void accept_waiting(uint64_t now_ms);
  void receive(Connection& c, uint64_t now_ms);
  void on_frame(Connection& c, const proto::Frame& frame, uint64_t now_ms);
  void on_hello(Connection& c, const proto::Frame& frame);
  bool auth_ok(const Connection& c, const proto::Frame& frame, std::string& why) const;
  void refuse(Connection& c, const proto::Frame& frame, proto::Status status);
  void forward(const Connection& c);
  void watch_node_output(const uint8_t* data, size_t len);
  void send_heartbeat(Connection& c);
  template <typename T>
  void send_own(Connection& c, const T& msg);
  // Refused or replaced: what is pending goes out, then our FIN; its close or kDrainMs ends it.
  void begin_close(Connection& c, const std::string& why);
  void finish_close_if_flushed(Connection& c);
  void close_now(Connection& c, const std::string& why);
  void reap();

  std::string host_;
  uint16_t port_ = 0;
  int listen_fd_ = -1;
  int urandom_fd_ = -1;
  LogSink log_;
  TcpLinkOptions options_;
  std::vector<std::unique_ptr<Connection>> conns_;
  Connection* owner_ = nullptr;
  // The node's state as last told, or a HELLO just handed to it: the owner's session is live.
  bool node_in_session_ = false;
  bool pass_open_ = false;
  std::vector<uint8_t> to_node_;
  // The node's own HEARTBEATs, watched so connections that are not the owner get the same figures.
  proto::FrameReceiver node_output_;
  proto::Heartbeat last_heartbeat_{};
  uint32_t dropped_frames_ = 0;
};

}  // namespace gaitlab::pi
