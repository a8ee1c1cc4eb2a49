#pragma once
// A session with one board over one transport: handshake, heartbeats, one JOINT_COMMAND answered
// by one SENSOR_SAMPLE (re-sent with its seq when the answer is late), e-stop, and re-handshake
// when the link dies. Waits follow the measured round trip. All time is the transport's clock():
// on the wall clock a background thread reads and beats; on a lockstep clock (a board simulated in
// this process) the thread that waits does, so host and board share one simulated time.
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
#include <vector>

#include "common/frame.hpp"
#include "host/link/clock.hpp"
#include "host/link/robot.hpp"
#include "host/link/rtt_estimator.hpp"
#include "host/link/transport.hpp"

namespace gaitlab::host {

// Host -> board heartbeat period. The board's watchdog (250 ms by default) fires after that long
// without a valid frame, and between episodes heartbeats are the only frames it gets. A 23-byte
// HEARTBEAT is lost with p = 1 - 0.99^23 = 21 % at 1 % byte loss: at 100 ms two lost in a row
// (p = 4 % per beat) trip the watchdog every few seconds; at 25 ms it takes nine in a row
// (p = 7e-7 per beat: one trip in ~10 h at 40 beats/s), for 920 bytes/s, 3.7 % of the
// 25 000 bytes/s a 250000-baud line carries each way.
inline constexpr std::chrono::milliseconds kHostHeartbeatPeriod{25};

struct SessionOptions {
  std::chrono::milliseconds first_heartbeat_wait{2000};  // a Mega resets when its USB port opens
  // Per HELLO attempt, and at least the retransmission timeout once a round trip was measured. A
  // CAPABILITIES answering any HELLO of the same handshake is taken, so a round trip longer than
  // this costs a duplicate HELLO, not the session.
  std::chrono::milliseconds hello_timeout{500};
  // The first wait for a request's answer before it is re-sent: at least this, else the measured
  // round trip's timeout (3 RTT at first); the same for the first kFlatCopies copies, then doubling
  // up to command_timeout. A command's duration_ms is added to each wait. The floor is low because
  // the estimate soon covers a Mega's move time (a copy sent while the move runs is not answered
  // twice), and every lost frame costs it once.
  std::chrono::milliseconds retransmit_timeout{50};
  std::chrono::milliseconds command_timeout{1000};
  std::chrono::milliseconds heartbeat_period{kHostHeartbeatPeriod};
  // A HELLO and its 6-joint CAPABILITIES are 86 bytes: at 1 % byte loss 58 % of exchanges lose one,
  // and three attempts failed one handshake in five; ten fail one in 230.
  int hello_attempts = 10;
  // Re-sends of one request (JOINT_COMMAND with its seq and kFlagRetransmit; CLEAR_ESTOP and
  // CONFIG_* as they are idempotent) before the link counts as dead. At 1 % byte loss a Mega's
  // command (25 bytes) or its sample (40) is lost 48 % of the time: 5 re-sends leave 1 command in
  // 80 to a re-handshake, 10 leave 1 in 3000. A dead link costs nothing extra: the board's
  // silence ends the wait first.
  int retransmits = 10;
  // Re-handshake (and re-open the port) when the link dies, then keep re-sending the request.
  bool reconnect = true;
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
  // Lets `d` pass on the session's clock with the link kept up (heartbeats out, the board's read):
  // the wall clock sleeps while the reader thread works; a lockstep clock runs the link meanwhile.
  void idle(std::chrono::milliseconds d);
  Clock& clock() const { return *clock_; }

  // CONFIG_GET / CONFIG_SET; both return the value the board holds afterwards. A refused key or
  // value is a LinkError naming both (the board keeps its old value). Setting HeartbeatTimeoutMs
  // also moves the session's own dead-board limit.
  int32_t config_get(proto::ConfigKey key);
  int32_t config_set(proto::ConfigKey key, int32_t value);

  struct Stats {
    uint64_t frames_ok = 0;         // frames this host decoded
    uint64_t bad_frames = 0;        // frames this host dropped (CRC, COBS, length, overflow, type)
    uint64_t reconnects = 0;
    uint64_t retransmits = 0;       // request copies re-sent after a wait without an answer
    uint64_t timeouts = 0;          // waits (HELLO or request) that ended without an answer
    uint64_t board_restarts = 0;    // the board's uptime went backwards
    uint64_t board_link_timeouts = 0;  // FAULT link_timeout: the board's watchdog fired
    uint64_t board_bad_frames = 0;  // as the board's last HEARTBEAT reports them
    uint64_t faults = 0;            // FAULT messages received
    uint64_t heartbeats_rx = 0;
    uint64_t heartbeats_tx = 0;
    double last_rtt_ms = 0.0;       // JOINT_COMMAND sent -> its SENSOR_SAMPLE received
    double rtt_ms = 0.0;            // smoothed link round trip (HELLO and requests), 0 = unknown
    proto::FaultCode last_fault = proto::FaultCode::None;
    std::string last_reconnect_reason;  // why the last re-handshake happened ("" = none)
  };
  Stats stats() const;

  std::optional<proto::SensorSample> last_sample() const;
  std::optional<proto::Heartbeat> last_heartbeat() const;
  // False once the board faulted the link or went silent (until the next successful handshake).
  bool alive() const;

 private:
  struct HelloSent {
    uint8_t seq;
    uint32_t nonce;
    uint32_t challenge;  // the board's challenge its auth answered
    Clock::time_point sent;
  };

  // What the caller thread is waiting for; the reader thread fills in the answer. Every copy of a
  // request (and every HELLO of a handshake) is listed, so a late answer to any of them counts.
  struct Pending {
    bool active = false;
    proto::MsgType type = proto::MsgType::Hello;
    std::vector<uint8_t> seqs;
    std::vector<HelloSent> hellos;
    int copies = 0;
    proto::ConfigKey config_key = proto::ConfigKey::HeartbeatTimeoutMs;  // CONFIG_VALUE has no ref_seq
    std::optional<int32_t> set_value;  // CONFIG_SET: an Ok answer must hold it (else it is stale)
    bool answered = false;
    Clock::time_point hello_sent{};  // of the HELLO the CAPABILITIES answered
    std::optional<proto::Capabilities> caps;
    std::optional<proto::SensorSample> sample;
    std::optional<proto::ConfigValue> config;
    std::optional<proto::Ack> ack;
    std::optional<proto::Nack> nack;
    bool has_seq(uint8_t seq) const;
  };
  // How a request goes out again: a JOINT_COMMAND keeps its seq and sets kFlagRetransmit so the
  // board does not move twice; idempotent requests simply go again.
  enum class Resend { SameSeq, NewSeq };

  Session(std::unique_ptr<Transport> transport, TransportFactory factory,
          const SessionOptions& options);

  void start_reader();
  void stop_reader();
  void reader_loop();
  // One slice of the link's work, ending at `until` at the latest: reads what came (waking for the
  // next heartbeat on time), judges the board's silence, beats when a heartbeat is due. A vanished
  // port sets port_gone_. On the reader thread, or in lockstep on the thread that waits.
  void pump(Clock::time_point until);
  // Under mutex_ (held by `lock`): waits until `done()` or `deadline` on clock_; lockstep pumps the
  // link meanwhile. Returns done().
  bool wait_for(std::unique_lock<std::mutex>& lock, Clock::time_point deadline,
                const std::function<bool()>& done);
  long long ms_since(Clock::time_point t0) const;
  void handle_frame(const proto::Frame& frame);
  void handle_heartbeat(const proto::Heartbeat& hb, uint8_t seq, Clock::time_point now);
  void send_heartbeat();
  // Under mutex_: ends the session's liveness with `why` (the first reason wins).
  void mark_dead(const std::string& why);
  // Under mutex_: why the board has no session, told apart by its uptime and faults.
  std::string no_session_reason(const std::string& what) const;

  // `fresh_port`: the port was just opened (a Mega resets then), so wait for its first heartbeat
  // before the HELLO; on a live port a re-handshake starts at once, heartbeats never pausing.
  void handshake(bool fresh_port);
  proto::Hello make_hello();
  std::string hello_refusal(const proto::Nack& nack) const;
  void reconnect(const std::string& why);
  // Prefixes `why` with the port unless it names it already.
  std::string named(const std::string& why) const;
  // Encodes one frame with the given seq and header flags into out; returns its length (0: too big).
  using Encoder = std::function<size_t(uint8_t seq, uint8_t flags, uint8_t* out, size_t cap)>;
  template <typename T>
  static Encoder encoder_of(const T& msg) {
    return [&msg](uint8_t seq, uint8_t flags, uint8_t* out, size_t cap) {
      return proto::encode_frame(msg, seq, out, cap, flags);
    };
  }
  // Encodes with `seq` (the next one when empty) and `flags`, runs `on_seq` under mutex_ before
  // the write so the answer cannot race the wait, and writes the frame. Returns the seq. A
  // `new_command` never takes the seq of the command before it: a lost first copy of it would be
  // re-sent flagged with that seq, and the board would answer the old command's sample instead of
  // moving (the 8-bit seq wraps every 256 frames, 6.4 s of heartbeats between two episodes).
  uint8_t send_with(const Encoder& encode, std::optional<uint8_t> seq, uint8_t flags,
                    const std::function<void(uint8_t)>& on_seq, bool new_command = false);
  template <typename T>
  void send_frame(const T& msg) {
    (void)send_with(encoder_of(msg), std::nullopt, 0, nullptr);
  }
  // Sends `msg`, re-sends it after each wait without an answer and re-handshakes when the link
  // dies; returns the answer (a copy of pending_), or throws LinkError once retries run out. A
  // NACK no_session is a dead link here, not an answer.
  Pending exchange(const Encoder& encode, proto::MsgType type, Resend resend,
                   std::chrono::milliseconds extra,
                   proto::ConfigKey config_key = proto::ConfigKey::HeartbeatTimeoutMs,
                   std::optional<int32_t> set_value = std::nullopt);
  std::chrono::milliseconds first_wait() const;  // under mutex_
  // Sends a CONFIG_GET or CONFIG_SET and waits for its CONFIG_VALUE.
  proto::ConfigValue config_request(const Encoder& encode, proto::MsgType type,
                                    proto::ConfigKey key, std::optional<int32_t> set_value);
  // Waits until the pending request is answered, the port is gone, (with `or_dead`) the link died,
  // or the deadline passes; true when answered.
  bool wait_answer(std::unique_lock<std::mutex>& lock, Clock::time_point deadline, bool or_dead);
  // What came instead of the expected answer, for messages ("an ACK (status ok)").
  static std::string answer_text(const Pending& p);

  std::string name_;  // the transport's describe(), for messages
  Clock* clock_;      // the transport's; every re-opened transport answers the same one
  bool lockstep_;     // clock_->lockstep(): no reader thread
  TransportFactory factory_;
  SessionOptions options_;

  // One request in flight: command() and resume() from several threads take turns.
  std::mutex call_mutex_;

  // Writers (caller thread and reader thread) serialise on write_mutex_; the transport is swapped
  // only with the reader stopped and write_mutex_ held.
  mutable std::mutex write_mutex_;
  std::unique_ptr<Transport> transport_;
  uint8_t tx_seq_ = 0;  // this host's frame counter (docs/protocol.md: +1 per frame sent)
  std::optional<uint8_t> last_command_seq_;  // under write_mutex_

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  Pending pending_;
  proto::Capabilities caps_{};
  bool session_up_ = false;   // handshake done: watch the board's heartbeats
  bool handshaking_ = false;  // a HELLO went out: heartbeats flow, so its session survives the wait
  bool dead_ = false;
  bool port_gone_ = false;
  bool refused_ = false;  // the last handshake was answered with a refusal (in use, secret, version)
  std::string dead_reason_;
  // Since the session started: what no_session_reason() tells a restart from a watchdog by.
  bool restart_seen_ = false;
  bool link_timeout_seen_ = false;
  std::string restart_note_;
  Clock::time_point last_board_heartbeat_{};
  Clock::time_point session_start_{};
  RttEstimator rtt_;
  // Karn: a re-sent request's answer is no sample, but bounds the round trip; the next request's
  // first wait starts there until an answer to a single copy gives the estimator a clean sample.
  std::chrono::milliseconds backed_off_{0};
  uint64_t heartbeats_rx_ = 0;
  uint64_t heartbeats_tx_ = 0;
  uint64_t faults_ = 0;
  uint64_t stale_capabilities_ = 0;
  uint64_t reconnects_ = 0;
  uint64_t retransmits_ = 0;
  uint64_t timeouts_ = 0;
  uint64_t board_restarts_ = 0;
  uint64_t board_link_timeouts_ = 0;
  uint64_t board_bad_frames_ = 0;
  double last_rtt_ms_ = 0.0;
  std::string last_reconnect_reason_;
  proto::FaultCode last_fault_ = proto::FaultCode::None;
  std::optional<proto::SensorSample> last_sample_;
  std::optional<proto::Heartbeat> last_heartbeat_;
  uint8_t last_heartbeat_seq_ = 0;  // its frame's seq
  proto::RxCounters rx_totals_{};  // copied from rx_ by the reader thread

  bool reader_stop_ = false;  // under mutex_
  std::thread reader_;
  // The reading thread's only (the reader, or in lockstep the one waiting).
  proto::FrameReceiver rx_;
  Clock::time_point next_heartbeat_{};
};

}  // namespace gaitlab::host
