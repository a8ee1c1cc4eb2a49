#pragma once
// A session with one board over one transport: handshake, heartbeats from a background thread,
// one JOINT_COMMAND answered by one SENSOR_SAMPLE, e-stop, and re-handshake when the link dies.
// Nothing here writes to stdout (the CLI owns it); every failure is a LinkError with a message.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "common/frame.hpp"
#include "host/link/robot.hpp"
#include "host/link/transport.hpp"

namespace gaitlab::host {

struct SessionOptions {
  std::chrono::milliseconds first_heartbeat_wait{2000};  // a Mega resets when its USB port opens
  std::chrono::milliseconds hello_timeout{500};          // per HELLO attempt
  std::chrono::milliseconds command_timeout{1000};       // on top of the command's duration_ms
  std::chrono::milliseconds heartbeat_period{100};       // host -> board
  int hello_attempts = 3;
  bool reconnect = true;  // re-handshake (and re-open the port) once when the link dies
  std::string secret;      // shared secret answering the board's HEARTBEAT challenge; empty: none
  bool take_over = false;  // HELLO kHelloTakeOver: replace another host's session (brat-node)
};

using TransportFactory = std::function<std::unique_ptr<Transport>()>;

class Session final : public Robot {
 public:
  // Handshakes before returning; throws LinkError. Without a factory a vanished port cannot be
  // re-opened, so reconnecting is limited to re-handshaking on the same transport.
  static std::unique_ptr<Session> open(std::unique_ptr<Transport> transport,
                                       const SessionOptions& options = {});
  static std::unique_ptr<Session> open(TransportFactory factory, const SessionOptions& options = {});
  // open_transport(port, baud) through a factory, so reconnects re-open the port.
  static std::unique_ptr<Session> open_port(const std::string& port, uint32_t baud = kDefaultBaud,
                                            const SessionOptions& options = {});

  ~Session() override;  // ESTOP, then the reader thread stops
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  const proto::Capabilities& capabilities() const override;
  RobotSample command(const proto::JointCommand& cmd) override;
  void stop() noexcept override;
  void resume() override;
  std::string describe() const override;

  // CONFIG_GET / CONFIG_SET; both return the value the board holds afterwards. A refused key or
  // value is a LinkError naming both (the board keeps its old value). Setting HeartbeatTimeoutMs
  // also moves the session's own dead-board limit.
  int32_t config_get(proto::ConfigKey key);
  int32_t config_set(proto::ConfigKey key, int32_t value);

  struct Stats {
    uint64_t frames_ok = 0;         // frames this host decoded
    uint64_t bad_frames = 0;        // frames this host dropped (CRC, COBS, length, overflow, type)
    uint64_t reconnects = 0;
    uint64_t board_bad_frames = 0;  // as the board's last HEARTBEAT reports them
    uint64_t faults = 0;            // FAULT messages received
    uint64_t heartbeats_rx = 0;
    uint64_t heartbeats_tx = 0;
    double last_rtt_ms = 0.0;       // JOINT_COMMAND sent -> its SENSOR_SAMPLE received
    proto::FaultCode last_fault = proto::FaultCode::None;
  };
  Stats stats() const;

  std::optional<proto::SensorSample> last_sample() const;
  std::optional<proto::Heartbeat> last_heartbeat() const;
  // False once the board faulted the link or went silent (until the next successful handshake).
  bool alive() const;

 private:
  using Clock = std::chrono::steady_clock;

  // What the caller thread is waiting for; the reader thread fills in the answer.
  struct Pending {
    bool active = false;
    proto::MsgType type = proto::MsgType::Hello;
    uint8_t seq = 0;
    uint32_t nonce = 0;
    bool answered = false;
    std::optional<proto::Capabilities> caps;
    std::optional<proto::SensorSample> sample;
    proto::ConfigKey config_key = proto::ConfigKey::HeartbeatTimeoutMs;  // CONFIG_VALUE has no ref_seq
    std::optional<proto::ConfigValue> config;
    std::optional<proto::Ack> ack;
    std::optional<proto::Nack> nack;
  };

  Session(std::unique_ptr<Transport> transport, TransportFactory factory,
          const SessionOptions& options);

  void start_reader();
  void stop_reader();
  void reader_loop();
  void handle_frame(const proto::Frame& frame);
  void send_heartbeat();

  void handshake();
  void reconnect(const std::string& why);
  // Re-handshakes first when the link died and reconnecting is allowed; throws LinkError otherwise.
  void ensure_alive();
  // Prefixes `why` with the port unless it names it already.
  std::string named(const std::string& why) const;
  // Encodes and sends `msg`, registering `pending` first so the answer cannot race the wait.
  template <typename T>
  uint8_t send_expecting(const T& msg, proto::MsgType type, uint32_t nonce = 0,
                         proto::ConfigKey config_key = proto::ConfigKey::HeartbeatTimeoutMs);
  template <typename T>
  void send_frame(const T& msg);
  // Sends a CONFIG_GET or CONFIG_SET and waits for its CONFIG_VALUE.
  template <typename T>
  proto::ConfigValue config_request(const T& msg, proto::MsgType type, proto::ConfigKey key);
  // Waits until the pending request is answered or the deadline passes; true when answered.
  bool wait_answer(std::unique_lock<std::mutex>& lock, Clock::time_point deadline);

  std::string name_;  // the transport's describe(), for messages
  TransportFactory factory_;
  SessionOptions options_;

  // One request in flight: command() and resume() from several threads take turns.
  std::mutex call_mutex_;

  // Writers (caller thread and reader thread) serialise on write_mutex_; the transport is swapped
  // only with the reader stopped and write_mutex_ held.
  mutable std::mutex write_mutex_;
  std::unique_ptr<Transport> transport_;
  proto::FrameWriter tx_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  Pending pending_;
  proto::Capabilities caps_{};
  bool session_up_ = false;   // handshake done: send heartbeats, watch the board's
  bool dead_ = false;
  bool port_gone_ = false;
  std::string dead_reason_;
  Clock::time_point last_board_heartbeat_{};
  Clock::time_point session_start_{};
  uint64_t heartbeats_rx_ = 0;
  uint64_t heartbeats_tx_ = 0;
  uint64_t faults_ = 0;
  uint64_t stale_capabilities_ = 0;
  uint64_t reconnects_ = 0;
  uint64_t board_bad_frames_ = 0;
  double last_rtt_ms_ = 0.0;
  proto::FaultCode last_fault_ = proto::FaultCode::None;
  std::optional<proto::SensorSample> last_sample_;
  std::optional<proto::Heartbeat> last_heartbeat_;
  proto::RxCounters rx_totals_{};  // copied from rx_ by the reader thread

  bool reader_stop_ = false;  // under mutex_
  std::thread reader_;
  proto::FrameReceiver rx_;   // reader thread only
};

}  // namespace gaitlab::host
