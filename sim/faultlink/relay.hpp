#pragma once
// The faulty cable as a program: bytes between a node (gaitlab-emu's or gaitlab-avr-sim's pty, or
// brat-node over TCP) and a host-side port it offers (a pty behind a symlink, like gaitlab-emu's, or
// a TCP listener), each direction through its own FaultInjector on the wall clock. An unplug closes
// the host side, so hostd sees its port vanish, and offers it again at the same place afterwards.
#include <signal.h>

#include <chrono>
#include <cstdint>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/faultlink/fault_injector.hpp"
#include "sim/faultlink/fault_schedule.hpp"
#include "sim/faultlink/frame_tap.hpp"

namespace gaitlab::faultlink {

struct RelayOptions {
  std::string node;        // a pty (or any tty) path, or tcp://host:port
  std::string host_pty;    // symlink to create for the host's pty...
  std::string listen;      // ...or tcp://ADDRESS:PORT to listen on (PORT 0: the kernel picks)
  FaultSchedule schedule;
  uint64_t seed = 1;
  std::string trace_path;  // JSON lines of the frames FrameTap picks out; empty: none
};

using EventSink = std::function<void(const nlohmann::json&)>;

// tcp://HOST:PORT (HOST may be [v6]); throws std::invalid_argument naming `url`.
struct TcpAddress {
  std::string host;
  uint16_t port = 0;
};
TcpAddress parse_tcp_url(const std::string& url, bool allow_port_zero);

class HostSide;
class NodeSide;

class Relay {
 public:
  // Opens the node end and offers the host end. Throws std::invalid_argument for a malformed
  // address, std::runtime_error when either end cannot be opened (both name the end and why).
  Relay(RelayOptions options, EventSink events);
  ~Relay();
  Relay(const Relay&) = delete;
  Relay& operator=(const Relay&) = delete;

  // Relays until `stop_fd` becomes readable (it is not read). `counter_requests` (a signal
  // handler's counter, may be null) prints the counters each time it changes. Throws
  // std::runtime_error when the node end goes away.
  void run(int stop_fd, const volatile sig_atomic_t* counter_requests = nullptr);

  // {"event":"counters","t_s":..,"to_node":{...},"to_host":{...},"unplugs":N}
  nlohmann::json counters_event() const;
  // "tcp://127.0.0.1:PORT" with the port bound, or the pty's symlink path.
  std::string host_address() const;

 private:
  int64_t now_us() const;
  void apply_transitions(int64_t t_us);
  void pump(int64_t t_us);

  RelayOptions options_;
  EventSink events_;
  std::chrono::steady_clock::time_point start_;
  std::unique_ptr<NodeSide> node_;
  std::unique_ptr<HostSide> host_;
  std::ofstream trace_;
  FaultInjector to_node_;
  FaultInjector to_host_;
  FrameTap tap_to_node_;
  FrameTap tap_to_host_;
  int64_t last_transition_us_ = -1;  // faults starting at 0 are announced on the first round
  bool unplugged_ = false;
  uint64_t unplugs_ = 0;
  std::vector<uint8_t> out_;
};

}  // namespace gaitlab::faultlink
