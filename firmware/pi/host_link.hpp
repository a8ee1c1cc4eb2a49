#pragma once
// The link to hostd: a serial port (the Pi's USB gadget /dev/ttyGS0, or a UART) or a TCP listener
// (tcp_host_link.hpp) that serves one owning host at a time. Non-blocking plain POSIX; the main
// loop polls the descriptors.
#include <poll.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace gaitlab::pi {

class HostLink {
 public:
  using LogSink = std::function<void(const std::string&)>;
  // A host that stops reading loses the oldest bytes past this; its receiver resyncs on frames.
  static constexpr size_t kMaxPendingTx = 64 * 1024;

  virtual ~HostLink() = default;
  virtual void add_poll_fds(std::vector<pollfd>& fds) const = 0;
  // Non-blocking: returns what arrived for the node, 0 when nothing did. Call it until it returns
  // 0 once per main-loop pass, before Node::poll().
  virtual size_t read(uint8_t* buf, size_t cap) = 0;
  // Non-blocking: sends what the peer takes now, keeps the rest for the next call.
  virtual void write(const uint8_t* data, size_t len) = 0;
  virtual bool connected() const = 0;
  virtual std::string describe() const = 0;
  // What the node's HEARTBEATs carry as challenge (Hal::link_challenge): the owning connection's
  // on a TCP link with a secret, else 0.
  virtual uint32_t challenge() const { return 0; }
  // Told after every Node::poll(): whether the node is in a session. A TCP link lets another
  // connection's HELLO in only while it is not (or with a take-over).
  virtual void set_node_in_session(bool in_session) { (void)in_session; }

 protected:
  // Sends pending on fd; false when the descriptor failed (not merely full).
  static bool flush_pending(int fd, std::vector<uint8_t>& pending);
  static void queue(std::vector<uint8_t>& pending, const uint8_t* data, size_t len);
};

class SerialHostLink final : public HostLink {
 public:
  static constexpr std::chrono::seconds kReopenInterval{1};
  // Throws std::runtime_error naming path and baud when the port cannot be opened at start-up.
  SerialHostLink(const std::string& path, int baud, LogSink log = {});
  ~SerialHostLink() override;
  SerialHostLink(const SerialHostLink&) = delete;
  SerialHostLink& operator=(const SerialHostLink&) = delete;
  void add_poll_fds(std::vector<pollfd>& fds) const override;
  size_t read(uint8_t* buf, size_t cap) override;
  void write(const uint8_t* data, size_t len) override;
  bool connected() const override { return fd_ >= 0; }
  std::string describe() const override;

 private:
  void reopen_if_due();

  std::string path_;
  int baud_;
  int fd_ = -1;
  std::vector<uint8_t> pending_;
  LogSink log_;
  bool hangup_reported_ = false;
  std::chrono::steady_clock::time_point next_reopen_{};
};

struct ListenAddress {
  std::string host;
  uint16_t port = 0;
};
// "tcp://HOST:PORT" (PORT 0 picks a free one). Throws std::invalid_argument naming the URL.
ListenAddress parse_listen_url(const std::string& url);

}  // namespace gaitlab::pi
