#include "host/link/session.hpp"

#include <cstdio>
#include <random>
#include <utility>

namespace gaitlab::host {
namespace {

using std::chrono::milliseconds;

// The reader's poll slice: bounds how late a heartbeat goes out and how fast the reader stops.
constexpr milliseconds kReadSlice{10};
// The board is declared dead after this many of its own heartbeat timeouts without a heartbeat.
constexpr int kSilentTimeouts = 3;
constexpr uint8_t kEstopReasonHost = 0;

std::string hex32(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", static_cast<unsigned>(v));
  return buf;
}

std::string version_text(uint8_t version, uint32_t schema) {
  return "v" + std::to_string(version) + " (schema " + hex32(schema) + ")";
}

std::string mismatch_text(uint8_t board_version, uint32_t board_schema) {
  return "board speaks protocol " + version_text(board_version, board_schema) +
         ", hostd speaks " + version_text(proto::kProtocolVersion, proto::kSchemaHash);
}

long long ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration_cast<milliseconds>(std::chrono::steady_clock::now() - t0).count();
}

RobotSample to_robot_sample(const proto::SensorSample& s, uint16_t fallback_lsb_per_g) {
  RobotSample out;
  out.counter = s.sample_counter;
  out.device_time_s = s.device_time_us * 1e-6;
  const uint16_t lsb = s.accel_lsb_per_g != 0 ? s.accel_lsb_per_g : fallback_lsb_per_g;
  for (size_t i = 0; i < 3; ++i) out.accel_g[i] = lsb != 0 ? double(s.accel_raw[i]) / lsb : 0.0;
  out.positions.assign(s.positions, s.positions + s.joint_count);
  out.flags = s.flags;
  return out;
}

}  // namespace

Session::Session(std::unique_ptr<Transport> transport, TransportFactory factory,
                 const SessionOptions& options)
    : factory_(std::move(factory)), options_(options), transport_(std::move(transport)) {
  if (!transport_ && factory_) transport_ = factory_();
  if (!transport_) throw LinkError("session: no transport");
  name_ = transport_->describe();
}

std::unique_ptr<Session> Session::open(std::unique_ptr<Transport> transport,
                                       const SessionOptions& options) {
  std::unique_ptr<Session> s(new Session(std::move(transport), nullptr, options));
  s->start_reader();
  s->handshake();
  return s;
}

std::unique_ptr<Session> Session::open(TransportFactory factory, const SessionOptions& options) {
  std::unique_ptr<Session> s(new Session(nullptr, std::move(factory), options));
  s->start_reader();
  s->handshake();
  return s;
}

std::unique_ptr<Session> Session::open_port(const std::string& port, uint32_t baud,
                                            const SessionOptions& options) {
  return open([port, baud] { return open_transport(port, baud); }, options);
}

Session::~Session() {
  stop();
  stop_reader();
}

// --- reader thread -------------------------------------------------------------------------------

void Session::start_reader() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    reader_stop_ = false;
  }
  reader_ = std::thread([this] { reader_loop(); });
}

void Session::stop_reader() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    reader_stop_ = true;
  }
  if (reader_.joinable()) reader_.join();
}

void Session::reader_loop() {
  uint8_t buf[256];
  Clock::time_point next_heartbeat = Clock::now();
  for (;;) {
    bool send_hb = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (reader_stop_) return;
    }
    try {
      const size_t n = transport_->read_some(buf, sizeof buf, kReadSlice);
      for (size_t i = 0; i < n; ++i)
        if (rx_.push(buf[i])) handle_frame(rx_.frame());
      const Clock::time_point now = Clock::now();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        rx_totals_ = rx_.counters();
        if (session_up_ && !dead_) {
          send_hb = now >= next_heartbeat;
          const milliseconds silent_limit{kSilentTimeouts * int(caps_.heartbeat_timeout_ms)};
          if (caps_.heartbeat_timeout_ms != 0 && now - last_board_heartbeat_ > silent_limit) {
            dead_ = true;
            dead_reason_ = "no HEARTBEAT from the board for " + std::to_string(silent_limit.count()) +
                           " ms";
            cv_.notify_all();
          }
        }
      }
      if (send_hb) {
        send_heartbeat();
        next_heartbeat = now + options_.heartbeat_period;
      }
    } catch (const LinkError& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      dead_ = true;
      port_gone_ = true;
      dead_reason_ = e.what();
      cv_.notify_all();
      return;
    }
  }
}

void Session::send_heartbeat() {
  proto::Heartbeat hb{};
  {
    std::lock_guard<std::mutex> lock(mutex_);
    hb.state = proto::NodeState::Ready;
    hb.last_fault = proto::FaultCode::None;
    hb.bad_frames = rx_totals_.bad_frames();
    hb.rx_overruns = 0;
    hb.uptime_ms = static_cast<uint32_t>(ms_since(session_start_));
  }
  send_frame(hb);
  std::lock_guard<std::mutex> lock(mutex_);
  ++heartbeats_tx_;
}

void Session::handle_frame(const proto::Frame& frame) {
  const Clock::time_point now = Clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  // Before any answer becomes visible, so a caller that got one also sees what preceded it.
  rx_totals_ = rx_.counters();
  switch (frame.header.type) {
    case proto::MsgType::Heartbeat: {
      proto::Heartbeat hb{};
      if (!proto::decode_frame(frame, hb)) return;
      last_heartbeat_ = hb;
      ++heartbeats_rx_;
      last_board_heartbeat_ = now;
      board_bad_frames_ = hb.bad_frames;
      // Heartbeats sent before the board took our HELLO arrive before its CAPABILITIES, so a
      // NoSession one during a session means the board restarted (a reset, a brown-out).
      if (hb.state == proto::NodeState::NoSession && session_up_ && !dead_) {
        dead_ = true;
        dead_reason_ = "the board restarted (its heartbeat says no_session)";
      }
      break;
    }
    case proto::MsgType::Capabilities: {
      proto::Capabilities caps{};
      if (!proto::decode_frame(frame, caps)) return;
      // A CAPABILITIES that does not echo our nonce answers someone else's (or an old) HELLO.
      if (!pending_.active || pending_.type != proto::MsgType::Hello ||
          caps.nonce_echo != pending_.nonce) {
        ++stale_capabilities_;
        return;
      }
      pending_.caps = caps;
      pending_.answered = true;
      break;
    }
    case proto::MsgType::SensorSample: {
      proto::SensorSample s{};
      if (!proto::decode_frame(frame, s)) return;
      last_sample_ = s;
      if (pending_.active && pending_.type == proto::MsgType::JointCommand &&
          s.command_seq == pending_.seq) {
        pending_.sample = s;
        pending_.answered = true;
      }
      break;
    }
    case proto::MsgType::ConfigValue: {
      proto::ConfigValue v{};
      if (!proto::decode_frame(frame, v)) return;
      if (pending_.active &&
          (pending_.type == proto::MsgType::ConfigGet || pending_.type == proto::MsgType::ConfigSet) &&
          v.key == pending_.config_key) {
        pending_.config = v;
        pending_.answered = true;
      }
      break;
    }
    case proto::MsgType::Ack: {
      proto::Ack ack{};
      if (!proto::decode_frame(frame, ack)) return;
      if (pending_.active && ack.ref_seq == pending_.seq && ack.ref_type == pending_.type) {
        pending_.ack = ack;
        pending_.answered = true;
      }
      break;
    }
    case proto::MsgType::Nack: {
      proto::Nack nack{};
      if (!proto::decode_frame(frame, nack)) return;
      if (pending_.active && nack.ref_seq == pending_.seq && nack.ref_type == pending_.type) {
        pending_.nack = nack;
        pending_.answered = true;
      }
      break;
    }
    case proto::MsgType::Fault: {
      proto::Fault fault{};
      if (!proto::decode_frame(frame, fault)) return;
      ++faults_;
      last_fault_ = fault.code;
      if (fault.code == proto::FaultCode::LinkTimeout && session_up_ && !dead_) {
        dead_ = true;
        dead_reason_ = "the board reported link_timeout";
      }
      break;
    }
    default:
      return;
  }
  cv_.notify_all();
}

// --- sending -------------------------------------------------------------------------------------

template <typename T>
void Session::send_frame(const T& msg) {
  std::lock_guard<std::mutex> wlock(write_mutex_);
  if (!transport_) throw LinkError(name_ + ": port is closed");
  uint8_t buf[proto::kMaxWireFrame];
  const size_t n = tx_.write(msg, buf, sizeof buf);
  if (n == 0) throw LinkError(name_ + ": message does not fit a frame");
  transport_->write(buf, n);
}

template <typename T>
uint8_t Session::send_expecting(const T& msg, proto::MsgType type, uint32_t nonce,
                                proto::ConfigKey config_key) {
  std::lock_guard<std::mutex> wlock(write_mutex_);
  if (!transport_) throw LinkError(name_ + ": port is closed");
  uint8_t buf[proto::kMaxWireFrame];
  const uint8_t seq = tx_.next_seq();
  const size_t n = tx_.write(msg, buf, sizeof buf);
  if (n == 0) throw LinkError(name_ + ": message does not fit a frame");
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_ = Pending{};
    pending_.active = true;
    pending_.type = type;
    pending_.seq = seq;
    pending_.nonce = nonce;
    pending_.config_key = config_key;
  }
  transport_->write(buf, n);
  return seq;
}

bool Session::wait_answer(std::unique_lock<std::mutex>& lock, Clock::time_point deadline) {
  cv_.wait_until(lock, deadline, [this] { return pending_.answered || port_gone_; });
  return pending_.answered;
}

// --- handshake and recovery ----------------------------------------------------------------------

void Session::handshake() {
  const Clock::time_point t0 = Clock::now();
  std::unique_lock<std::mutex> lock(mutex_);
  session_up_ = false;
  stale_capabilities_ = 0;
  // Opening a Mega's USB port resets it; its first HEARTBEAT says the bootloader is done. A board
  // that never sends one still gets its HELLOs below.
  const uint64_t heartbeats_before = heartbeats_rx_;
  cv_.wait_until(lock, t0 + options_.first_heartbeat_wait,
                 [&] { return heartbeats_rx_ > heartbeats_before || port_gone_; });
  std::random_device entropy;
  for (int attempt = 0; attempt < options_.hello_attempts; ++attempt) {
    if (port_gone_) throw LinkError(named(dead_reason_));
    const proto::Hello hello{proto::kProtocolVersion, proto::kSchemaHash, entropy(), 0, {}};
    lock.unlock();
    send_expecting(hello, proto::MsgType::Hello, hello.nonce);
    lock.lock();
    const bool answered = wait_answer(lock, Clock::now() + options_.hello_timeout);
    pending_.active = false;
    if (!answered) continue;
    if (pending_.nack) {
      const proto::Nack& nack = *pending_.nack;
      if (nack.status == proto::Status::VersionMismatch ||
          nack.status == proto::Status::SchemaMismatch)
        throw LinkError(name_ + ": " + mismatch_text(nack.board_version, nack.board_schema));
      throw LinkError(name_ + ": board refused HELLO: " + proto::status_name(nack.status));
    }
    const proto::Capabilities& caps = *pending_.caps;
    if (caps.protocol_version != proto::kProtocolVersion || caps.schema_hash != proto::kSchemaHash)
      throw LinkError(name_ + ": " + mismatch_text(caps.protocol_version, caps.schema_hash));
    caps_ = caps;
    session_up_ = true;
    dead_ = false;
    dead_reason_.clear();
    session_start_ = last_board_heartbeat_ = Clock::now();
    return;
  }
  if (port_gone_) throw LinkError(named(dead_reason_));
  std::string msg = "no answer from " + name_ + " within " + std::to_string(ms_since(t0)) + " ms";
  msg += " (" + std::to_string(heartbeats_rx_ - heartbeats_before) + " heartbeats, " +
         std::to_string(options_.hello_attempts) + " HELLOs";
  if (stale_capabilities_ != 0)
    msg += ", " + std::to_string(stale_capabilities_) + " CAPABILITIES with a wrong nonce ignored";
  msg += ")";
  throw LinkError(msg);
}

void Session::reconnect(const std::string& why) {
  bool gone = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    gone = port_gone_;
    session_up_ = false;
  }
  if (gone) {
    if (!factory_) throw LinkError(named(why) + " (no factory to re-open the port)");
    stop_reader();
    {
      std::lock_guard<std::mutex> wlock(write_mutex_);
      transport_.reset();
    }
    // A USB adapter that was unplugged or reset needs a moment to re-enumerate.
    const Clock::time_point deadline = Clock::now() + options_.first_heartbeat_wait;
    for (;;) {
      try {
        std::unique_ptr<Transport> t = factory_();
        std::lock_guard<std::mutex> wlock(write_mutex_);
        transport_ = std::move(t);
        name_ = transport_->describe();
        break;
      } catch (const LinkError& e) {
        if (Clock::now() >= deadline)
          throw LinkError(named(why) + "; re-opening failed: " + e.what());
        std::this_thread::sleep_for(milliseconds(100));
      }
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      port_gone_ = false;
      dead_ = false;
    }
    start_reader();
  }
  handshake();
  std::lock_guard<std::mutex> lock(mutex_);
  ++reconnects_;
}

void Session::ensure_alive() {
  std::string why;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!dead_) return;
    why = dead_reason_;
  }
  if (!options_.reconnect) throw LinkError(named("link is dead: " + why));
  reconnect(why);
}

// --- Robot ---------------------------------------------------------------------------------------

const proto::Capabilities& Session::capabilities() const { return caps_; }

RobotSample Session::command(const proto::JointCommand& cmd) {
  if (cmd.count > proto::kMaxJoints)
    throw LinkError(name_ + ": JOINT_COMMAND with " + std::to_string(cmd.count) +
                    " joints (at most " + std::to_string(proto::kMaxJoints) + ")");
  std::lock_guard<std::mutex> call(call_mutex_);
  ensure_alive();
  const milliseconds wait = options_.command_timeout + milliseconds(cmd.duration_ms);
  for (int attempt = 0;; ++attempt) {
    const Clock::time_point t0 = Clock::now();
    uint8_t seq = 0;
    std::string why;
    try {
      seq = send_expecting(cmd, proto::MsgType::JointCommand);
    } catch (const LinkError& e) {
      // The write failed: the port is gone, and only re-opening it can help.
      std::lock_guard<std::mutex> lock(mutex_);
      port_gone_ = dead_ = true;
      dead_reason_ = why = e.what();
    }
    if (why.empty()) {
      std::unique_lock<std::mutex> lock(mutex_);
      const bool answered = wait_answer(lock, t0 + wait);
      pending_.active = false;
      if (answered && pending_.sample) {
        last_rtt_ms_ = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        return to_robot_sample(*pending_.sample, caps_.accel_lsb_per_g);
      }
      if (answered && pending_.nack->status == proto::Status::NoSession) {
        why = "the board has no session for JOINT_COMMAND seq " + std::to_string(seq) +
              " (it restarted?)";
        dead_ = true;
        dead_reason_ = why;
      } else if (answered) {  // any other NACK is an answer, not a dead link: no retry
        throw LinkError(name_ + ": board rejected JOINT_COMMAND seq " + std::to_string(seq) + ": " +
                        proto::status_name(pending_.nack->status));
      } else {
        why = port_gone_ ? dead_reason_
                       : "no SENSOR_SAMPLE for JOINT_COMMAND seq " + std::to_string(seq) +
                             " within " + std::to_string(wait.count()) + " ms";
      }
    }
    if (!options_.reconnect || attempt > 0) throw LinkError(named(why));
    reconnect(why);
  }
}

void Session::stop() noexcept {
  try {
    send_frame(proto::Estop{kEstopReasonHost});
  } catch (...) {
    // Best effort by contract: stop() runs on every exit path, including a vanished port.
  }
}

void Session::resume() {
  std::lock_guard<std::mutex> call(call_mutex_);
  ensure_alive();
  const Clock::time_point t0 = Clock::now();
  const uint8_t seq = send_expecting(proto::ClearEstop{}, proto::MsgType::ClearEstop);
  std::unique_lock<std::mutex> lock(mutex_);
  const bool answered = wait_answer(lock, t0 + options_.command_timeout);
  pending_.active = false;
  if (answered && pending_.ack && pending_.ack->status == proto::Status::Ok) return;
  if (answered) {
    const proto::Status status = pending_.ack ? pending_.ack->status : pending_.nack->status;
    throw LinkError(name_ + ": board refused CLEAR_ESTOP: " + proto::status_name(status));
  }
  if (port_gone_) throw LinkError(named(dead_reason_));
  throw LinkError(name_ + ": no ACK for CLEAR_ESTOP seq " + std::to_string(seq) + " within " +
                  std::to_string(options_.command_timeout.count()) + " ms");
}

template <typename T>
proto::ConfigValue Session::config_request(const T& msg, proto::MsgType type, proto::ConfigKey key) {
  std::lock_guard<std::mutex> call(call_mutex_);
  ensure_alive();
  const Clock::time_point t0 = Clock::now();
  // CONFIG_VALUE carries no ref_seq: it is matched by key.
  const uint8_t seq = send_expecting(msg, type, 0, key);
  std::unique_lock<std::mutex> lock(mutex_);
  const bool answered = wait_answer(lock, t0 + options_.command_timeout);
  pending_.active = false;
  const std::string what = std::string(proto::msg_type_name(type)) + " key " +
                           std::to_string(static_cast<int>(key));
  if (answered && pending_.config) return *pending_.config;
  if (answered)
    throw LinkError(name_ + ": board refused " + what + ": " +
                    proto::status_name(pending_.nack->status));
  if (port_gone_) throw LinkError(named(dead_reason_));
  throw LinkError(name_ + ": no CONFIG_VALUE for " + what + " (seq " + std::to_string(seq) +
                  ") within " + std::to_string(options_.command_timeout.count()) + " ms");
}

int32_t Session::config_get(proto::ConfigKey key) {
  const proto::ConfigValue v = config_request(proto::ConfigGet{key}, proto::MsgType::ConfigGet, key);
  if (v.status != proto::Status::Ok)
    throw LinkError(name_ + ": board refused CONFIG_GET key " + std::to_string(int(key)) + ": " +
                    proto::status_name(v.status));
  return v.value;
}

int32_t Session::config_set(proto::ConfigKey key, int32_t value) {
  const proto::ConfigValue v =
      config_request(proto::ConfigSet{key, value}, proto::MsgType::ConfigSet, key);
  if (v.status != proto::Status::Ok)
    throw LinkError(name_ + ": board refused CONFIG_SET key " + std::to_string(int(key)) + " = " +
                    std::to_string(value) + ": " + proto::status_name(v.status) + " (keeps " +
                    std::to_string(v.value) + ")");
  if (key == proto::ConfigKey::HeartbeatTimeoutMs && v.value > 0 && v.value <= 0xFFFF) {
    std::lock_guard<std::mutex> lock(mutex_);
    caps_.heartbeat_timeout_ms = static_cast<uint16_t>(v.value);
  }
  return v.value;
}

std::string Session::describe() const { return name_; }

std::string Session::named(const std::string& why) const {
  // Transport errors already name the port ("serial /dev/ttyUSB0: port gone"); do not repeat it.
  const std::string port = name_.substr(0, name_.find(" @ "));
  return why.find(port) != std::string::npos ? why : name_ + ": " + why;
}

Session::Stats Session::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  Stats s;
  s.frames_ok = rx_totals_.frames_ok;
  s.bad_frames = rx_totals_.bad_frames();
  s.reconnects = reconnects_;
  s.board_bad_frames = board_bad_frames_;
  s.faults = faults_;
  s.heartbeats_rx = heartbeats_rx_;
  s.heartbeats_tx = heartbeats_tx_;
  s.last_rtt_ms = last_rtt_ms_;
  s.last_fault = last_fault_;
  return s;
}

std::optional<proto::SensorSample> Session::last_sample() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_sample_;
}

std::optional<proto::Heartbeat> Session::last_heartbeat() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_heartbeat_;
}

bool Session::alive() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return session_up_ && !dead_;
}

}  // namespace gaitlab::host
