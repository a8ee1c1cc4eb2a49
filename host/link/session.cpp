// The session's link half: the reader thread (frames in, heartbeats out, liveness), the handshake
// and recovery. Requests (commands, e-stop, config) are in session_requests.cpp.
#include <algorithm>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <utility>

#include "common/hmac_sha256.hpp"
#include "host/link/pty_identity.hpp"
#include "host/link/session.hpp"

namespace gaitlab::host {
namespace {

using std::chrono::milliseconds;

// The reader's longest poll slice: bounds how fast the reader stops and how stale liveness is.
constexpr milliseconds kReadSlice{10};
// The board is declared dead after this many of its own heartbeat timeouts without a heartbeat,
// and never sooner than kMinSilence: it heartbeats every 100 ms, and with a 50 ms watchdog 3
// timeouts would be one lost heartbeat. At 1 % byte loss 10 in a row go missing once in ~160 h.
// (The host's verdict only decides when to re-handshake; the board's own watchdog stops motors.)
constexpr int kSilentTimeouts = 3;
constexpr milliseconds kMinSilence{1000};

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

std::string ipv4_text(uint32_t addr, uint16_t port) {
  return std::to_string(addr >> 24) + "." + std::to_string((addr >> 16) & 0xFF) + "." +
         std::to_string((addr >> 8) & 0xFF) + "." + std::to_string(addr & 0xFF) + ":" +
         std::to_string(port);
}

}  // namespace

bool Session::Pending::has_seq(uint8_t seq) const {
  return std::find(seqs.begin(), seqs.end(), seq) != seqs.end();
}

Session::Session(std::unique_ptr<Transport> transport, TransportFactory factory,
                 const SessionOptions& options)
    : factory_(std::move(factory)), options_(options), transport_(std::move(transport)) {
  if (!transport_ && factory_) transport_ = factory_();
  if (!transport_) throw LinkError("session: no transport");
  name_ = transport_->describe();
  clock_ = &transport_->clock();
  lockstep_ = clock_->lockstep();
}

long long Session::ms_since(Clock::time_point t0) const {
  return std::chrono::duration_cast<milliseconds>(clock_->now() - t0).count();
}

std::unique_ptr<Session> Session::open(std::unique_ptr<Transport> transport,
                                       const SessionOptions& options) {
  std::unique_ptr<Session> s(new Session(std::move(transport), nullptr, options));
  s->start_reader();
  s->handshake(true);
  return s;
}

std::unique_ptr<Session> Session::open(TransportFactory factory, const SessionOptions& options) {
  std::unique_ptr<Session> s(new Session(nullptr, std::move(factory), options));
  s->start_reader();
  s->handshake(true);
  return s;
}

std::unique_ptr<Session> Session::open_port(const std::string& port, uint32_t baud,
                                            const SessionOptions& options) {
  // A re-open must reach the pty of the first open, not a stranger's that took its number.
  auto first_pty = std::make_shared<std::optional<PtyIdentity>>();
  return open(
      [port, baud, first_pty] {
        if (*first_pty) require_same_pty(port, **first_pty);
        std::unique_ptr<Transport> t = open_transport(port, baud);
        if (!*first_pty) *first_pty = pty_identity(port);
        return t;
      },
      options);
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
  next_heartbeat_ = clock_->now();
  // In lockstep nothing may run between two calls into the session: the waits pump instead.
  if (!lockstep_) reader_ = std::thread([this] { reader_loop(); });
}

void Session::stop_reader() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    reader_stop_ = true;
  }
  if (reader_.joinable()) reader_.join();
}

void Session::reader_loop() {
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (reader_stop_ || port_gone_) return;
    }
    pump(clock_->now() + kReadSlice);
  }
}

void Session::pump(Clock::time_point until) {
  uint8_t buf[256];
  bool beating = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (port_gone_) {
      // Nothing to read any more, yet a wait on a lockstep clock must still end.
      if (lockstep_) clock_->sleep_until(until);
      return;
    }
    beating = handshaking_ || (session_up_ && !dead_);
  }
  try {
    const Clock::time_point start = clock_->now();
    // Wake for the next heartbeat on time: a late one eats into the board's watchdog margin.
    Clock::time_point slice_end = std::min(until, start + kReadSlice);
    if (beating) slice_end = std::min(slice_end, std::max(start, next_heartbeat_));
    // Rounded up: a read that ends before the heartbeat is due only spins.
    const milliseconds slice = std::max(milliseconds(0), std::chrono::ceil<milliseconds>(slice_end - start));
    const size_t n = transport_->read_some(buf, sizeof buf, slice);
    for (size_t i = 0; i < n; ++i)
      if (rx_.push(buf[i])) handle_frame(rx_.frame());
    // A transport that does not move a lockstep clock (it has no simulation behind it) gets its
    // timeout all the same.
    if (lockstep_ && n == 0 && clock_->now() < slice_end) clock_->sleep_until(slice_end);
    const Clock::time_point now = clock_->now();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      rx_totals_ = rx_.counters();
      beating = handshaking_ || (session_up_ && !dead_);
      if (session_up_ && !dead_) {
        const milliseconds silent_limit =
            std::max(kMinSilence, milliseconds(kSilentTimeouts * int(caps_.heartbeat_timeout_ms)));
        if (caps_.heartbeat_timeout_ms != 0 && now - last_board_heartbeat_ > silent_limit)
          mark_dead("no HEARTBEAT from the board for " + std::to_string(silent_limit.count()) + " ms");
      }
    }
    if (beating && now >= next_heartbeat_) {
      send_heartbeat();
      // Keep the schedule (no drift from late wake-ups) unless it fell a whole period behind.
      next_heartbeat_ += options_.heartbeat_period;
      if (next_heartbeat_ < now) next_heartbeat_ = now + options_.heartbeat_period;
    }
  } catch (const LinkError& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    dead_ = true;
    port_gone_ = true;
    dead_reason_ = e.what();
    cv_.notify_all();
  }
}

bool Session::wait_for(std::unique_lock<std::mutex>& lock, Clock::time_point deadline,
                       const std::function<bool()>& done) {
  if (!lockstep_) return cv_.wait_until(lock, deadline, done);
  while (!done() && clock_->now() < deadline) {
    lock.unlock();
    pump(deadline);
    lock.lock();
  }
  return done();
}

void Session::send_heartbeat() {
  proto::Heartbeat hb{};  // the board reads no field of ours; the challenge is the board's to send
  {
    std::lock_guard<std::mutex> lock(mutex_);
    hb.state = proto::NodeState::Ready;
    hb.last_fault = proto::FaultCode::None;
    hb.bad_frames = rx_totals_.bad_frames();
    hb.uptime_ms = static_cast<uint32_t>(ms_since(session_start_));
  }
  send_frame(hb);
  std::lock_guard<std::mutex> lock(mutex_);
  ++heartbeats_tx_;
}

void Session::mark_dead(const std::string& why) {
  if (!session_up_ || dead_) return;
  dead_ = true;
  dead_reason_ = why;
  cv_.notify_all();
}

std::string Session::no_session_reason(const std::string& what) const {
  const std::string uptime =
      last_heartbeat_ ? std::to_string(last_heartbeat_->uptime_ms) + " ms" : "unknown";
  if (restart_seen_) return "the board restarted (" + restart_note_ + "): " + what;
  const bool watchdog = link_timeout_seen_ ||
                        (last_heartbeat_ && last_heartbeat_->last_fault == proto::FaultCode::LinkTimeout);
  if (watchdog)
    return "the board's watchdog ended the session (" + what + "; fault link_timeout, uptime " +
           uptime + " and rising: not a restart)";
  // A restarted node answers before its first heartbeat: the handshake may still show a restart.
  return "the board ended the session (" + what + "; no restart seen, last uptime " + uptime + ")";
}

void Session::handle_heartbeat(const proto::Heartbeat& hb, uint8_t seq, Clock::time_point now) {
  // A link that duplicates frames repeats a heartbeat whole, its seq included.
  const bool repeat = last_heartbeat_ && hb.uptime_ms == last_heartbeat_->uptime_ms && seq == last_heartbeat_seq_;
  if (repeat) return;
  // Heartbeats are 100 ms apart, so an uptime that did not rise (a board restarted within its
  // first heartbeat period sends 0 twice) means a restart as surely as one that fell.
  const bool went_back = last_heartbeat_ && hb.uptime_ms <= last_heartbeat_->uptime_ms;
  if (went_back) {
    ++board_restarts_;
    restart_seen_ = true;
    restart_note_ = "its uptime went from " + std::to_string(last_heartbeat_->uptime_ms) + " to " +
                    std::to_string(hb.uptime_ms) + " ms";
  }
  last_heartbeat_ = hb;
  last_heartbeat_seq_ = seq;
  ++heartbeats_rx_;
  last_board_heartbeat_ = now;
  board_bad_frames_ = hb.bad_frames;
  // Heartbeats sent before the board took our HELLO arrive before its CAPABILITIES, so a
  // NoSession one during a session means the board ended it: restarted or its watchdog fired.
  if (went_back) mark_dead("the board restarted (" + restart_note_ + ")");
  if (hb.state == proto::NodeState::NoSession) mark_dead(no_session_reason("its heartbeat says no_session"));
}

void Session::handle_frame(const proto::Frame& frame) {
  const Clock::time_point now = clock_->now();
  std::lock_guard<std::mutex> lock(mutex_);
  // Before any answer becomes visible, so a caller that got one also sees what preceded it.
  rx_totals_ = rx_.counters();
  const bool waiting = pending_.active && !pending_.answered;
  switch (frame.header.type) {
    case proto::MsgType::Heartbeat: {
      proto::Heartbeat hb{};
      if (!proto::decode_frame(frame, hb)) return;
      handle_heartbeat(hb, frame.header.seq, now);
      break;
    }
    case proto::MsgType::Capabilities: {
      proto::Capabilities caps{};
      if (!proto::decode_frame(frame, caps)) return;
      // A CAPABILITIES echoing no nonce of this handshake answers someone else's (or an old) HELLO.
      const auto hello = std::find_if(pending_.hellos.begin(), pending_.hellos.end(),
                                      [&](const HelloSent& h) { return h.nonce == caps.nonce_echo; });
      if (!waiting || pending_.type != proto::MsgType::Hello || hello == pending_.hellos.end()) {
        ++stale_capabilities_;
        return;
      }
      pending_.caps = caps;
      pending_.hello_sent = hello->sent;
      pending_.answered = true;
      break;
    }
    case proto::MsgType::SensorSample: {
      proto::SensorSample s{};
      if (!proto::decode_frame(frame, s)) return;
      last_sample_ = s;
      if (waiting && pending_.type == proto::MsgType::JointCommand && pending_.has_seq(s.command_seq)) {
        pending_.sample = s;
        pending_.answered = true;
      }
      break;
    }
    case proto::MsgType::ConfigValue: {
      proto::ConfigValue v{};
      if (!proto::decode_frame(frame, v)) return;
      const bool config = pending_.type == proto::MsgType::ConfigGet || pending_.type == proto::MsgType::ConfigSet;
      // An Ok CONFIG_SET answer holding another value answers an earlier request of the key.
      const bool stale = pending_.set_value && v.status == proto::Status::Ok && v.value != *pending_.set_value;
      if (waiting && config && v.key == pending_.config_key && !stale) {
        pending_.config = v;
        pending_.answered = true;
      }
      break;
    }
    case proto::MsgType::Ack: {
      proto::Ack ack{};
      if (!proto::decode_frame(frame, ack)) return;
      if (waiting && ack.ref_type == pending_.type && pending_.has_seq(ack.ref_seq)) {
        pending_.ack = ack;
        pending_.answered = true;
      }
      break;
    }
    case proto::MsgType::Nack: {
      proto::Nack nack{};
      if (!proto::decode_frame(frame, nack)) return;
      if (!waiting || nack.ref_type != pending_.type || !pending_.has_seq(nack.ref_seq)) return;
      // Busy for a command we re-sent: the board is still executing that very command (the copy
      // came during its move); its sample follows.
      if (nack.status == proto::Status::Busy && pending_.type == proto::MsgType::JointCommand &&
          pending_.copies > 1)
        return;
      pending_.nack = nack;
      pending_.answered = true;
      break;
    }
    case proto::MsgType::Fault: {
      proto::Fault fault{};
      if (!proto::decode_frame(frame, fault)) return;
      ++faults_;
      last_fault_ = fault.code;
      if (fault.code == proto::FaultCode::LinkTimeout) {
        ++board_link_timeouts_;
        link_timeout_seen_ = true;
        mark_dead("the board's watchdog fired: no frame from hostd reached it for " +
                  std::to_string(fault.detail) + " ms (FAULT link_timeout)");
      }
      break;
    }
    default:
      return;
  }
  cv_.notify_all();
}

// --- sending -------------------------------------------------------------------------------------

uint8_t Session::send_with(const Encoder& encode, std::optional<uint8_t> seq, uint8_t flags,
                           const std::function<void(uint8_t)>& on_seq, bool new_command) {
  std::lock_guard<std::mutex> wlock(write_mutex_);
  if (!transport_) throw LinkError(name_ + ": port is closed");
  uint8_t buf[proto::kMaxWireFrame];
  if (!seq && new_command && last_command_seq_ == tx_seq_) ++tx_seq_;
  const uint8_t s = seq ? *seq : tx_seq_;
  const size_t n = encode(s, flags, buf, sizeof buf);
  if (n == 0) throw LinkError(name_ + ": message does not fit a frame");
  if (!seq) ++tx_seq_;
  if (new_command) last_command_seq_ = s;
  if (on_seq) {
    std::lock_guard<std::mutex> lock(mutex_);
    on_seq(s);
  }
  transport_->write(buf, n);
  return s;
}

bool Session::wait_answer(std::unique_lock<std::mutex>& lock, Clock::time_point deadline,
                          bool or_dead) {
  (void)wait_for(lock, deadline, [&] { return pending_.answered || port_gone_ || (or_dead && dead_); });
  return pending_.answered;
}

// --- handshake and recovery ----------------------------------------------------------------------

proto::Hello Session::make_hello() {
  static thread_local std::random_device entropy;
  proto::Hello hello{proto::kProtocolVersion, proto::kSchemaHash, entropy(), 0, {}};
  if (options_.take_over) hello.flags |= proto::kHelloTakeOver;
  return hello;
}

std::string Session::hello_refusal(const proto::Nack& nack) const {
  switch (nack.status) {
    case proto::Status::VersionMismatch:
    case proto::Status::SchemaMismatch:
      return name_ + ": " + mismatch_text(nack.board_version, nack.board_schema);
    case proto::Status::InUse:
      return name_ + ": the robot is in use by " + ipv4_text(nack.owner_addr, nack.owner_port) +
             " (hostd --take-over takes it)";
    case proto::Status::Unauthorized:
      return name_ + ": the robot refused our HELLO: wrong or missing shared secret (--secret-file)";
    default:
      return name_ + ": board refused HELLO: " + proto::status_name(nack.status);
  }
}

void Session::handshake(bool fresh_port) {
  const Clock::time_point t0 = clock_->now();
  std::unique_lock<std::mutex> lock(mutex_);
  session_up_ = false;
  dead_ = false;
  refused_ = false;
  stale_capabilities_ = 0;
  // Opening a Mega's USB port resets it; its first HEARTBEAT says the bootloader is done. A board
  // that never sends one still gets its HELLOs below.
  const uint64_t heartbeats_before = heartbeats_rx_;
  if (fresh_port)
    (void)wait_for(lock, t0 + options_.first_heartbeat_wait,
                   [&] { return heartbeats_rx_ > heartbeats_before || port_gone_; });
  pending_ = Pending{};
  pending_.active = true;
  pending_.type = proto::MsgType::Hello;
  // The board's watchdog runs from the moment it takes a HELLO, a round trip before we know: the
  // heartbeats start with the first HELLO (a board outside a session ignores them).
  handshaking_ = true;
  const auto fail = [&](const std::string& msg) {
    handshaking_ = false;
    pending_.active = false;
    throw LinkError(msg);
  };
  const bool had_caps = caps_.protocol_version != 0;
  const uint8_t previous_reset_cause = caps_.reset_cause;
  for (int attempt = 0; attempt < options_.hello_attempts; ++attempt) {
    if (port_gone_) fail(named(dead_reason_));
    proto::Hello hello = make_hello();
    const uint32_t challenge = last_heartbeat_ ? last_heartbeat_->challenge : 0;
    if (!options_.secret.empty())
      hello_auth(reinterpret_cast<const uint8_t*>(options_.secret.data()), options_.secret.size(),
                 challenge, hello.nonce, hello.auth);
    const milliseconds wait = rtt_.timeout(options_.hello_timeout);
    lock.unlock();
    try {
      (void)send_with(encoder_of(hello), std::nullopt, 0, [&](uint8_t seq) {
        pending_.seqs.push_back(seq);
        pending_.hellos.push_back({seq, hello.nonce, challenge, clock_->now()});
      });
    } catch (const LinkError& e) {
      lock.lock();
      fail(e.what());
    }
    lock.lock();
    // An Unauthorized answering a HELLO whose challenge the board has replaced since (it answered
    // an earlier HELLO whose CAPABILITIES was lost) is stale: the HELLOs after it may still pass.
    const auto stale_refusal = [&] {
      if (!pending_.nack || pending_.nack->status != proto::Status::Unauthorized) return false;
      const uint8_t seq = pending_.nack->ref_seq;
      const auto refused = std::find_if(pending_.hellos.begin(), pending_.hellos.end(),
                                        [&](const HelloSent& h) { return h.seq == seq; });
      const uint32_t now_challenge = last_heartbeat_ ? last_heartbeat_->challenge : 0;
      return refused != pending_.hellos.end() && refused->challenge != now_challenge;
    };
    const Clock::time_point deadline = clock_->now() + wait;
    bool answered = wait_answer(lock, deadline, false);
    while (answered && stale_refusal()) {
      pending_.nack.reset();
      pending_.answered = false;
      answered = wait_answer(lock, deadline, false);
    }
    if (!answered) {
      ++timeouts_;
      continue;
    }
    // The board answered, and no retry changes its answer.
    refused_ = pending_.nack || !pending_.caps;
    if (pending_.nack) fail(hello_refusal(*pending_.nack));
    if (!pending_.caps) fail(name_ + ": board answered HELLO with " + answer_text(pending_) + ", not CAPABILITIES");
    const proto::Capabilities caps = *pending_.caps;
    refused_ = caps.protocol_version != proto::kProtocolVersion || caps.schema_hash != proto::kSchemaHash;
    if (refused_) fail(name_ + ": " + mismatch_text(caps.protocol_version, caps.schema_hash));
    rtt_.add(ms_between(pending_.hello_sent, clock_->now()));
    // A reset cause that changed says the board restarted even when no heartbeat showed it.
    if (had_caps && previous_reset_cause != caps.reset_cause && !restart_seen_) {
      ++board_restarts_;
      last_reconnect_reason_ += "; the board restarted (reset cause " + std::to_string(caps.reset_cause) +
                                ", was " + std::to_string(previous_reset_cause) + ")";
    }
    // The heartbeats that came during a re-handshake may show what its reason could not yet.
    if (restart_seen_ && !last_reconnect_reason_.empty() &&
        last_reconnect_reason_.find("restarted") == std::string::npos)
      last_reconnect_reason_ = "the board restarted (" + restart_note_ + "); first seen as: " + last_reconnect_reason_;
    caps_ = caps;
    pending_.active = false;
    handshaking_ = false;
    session_up_ = true;
    dead_ = false;
    dead_reason_.clear();
    restart_seen_ = link_timeout_seen_ = false;
    session_start_ = last_board_heartbeat_ = clock_->now();
    return;
  }
  if (port_gone_) fail(named(dead_reason_));
  std::string msg = "no answer from " + name_ + " within " + std::to_string(ms_since(t0)) + " ms";
  msg += " (" + std::to_string(heartbeats_rx_ - heartbeats_before) + " heartbeats, " +
         std::to_string(options_.hello_attempts) + " HELLOs";
  if (stale_capabilities_ != 0)
    msg += ", " + std::to_string(stale_capabilities_) + " CAPABILITIES with a wrong nonce ignored";
  msg += ")";
  fail(msg);
}

void Session::reconnect(const std::string& why) {
  bool gone = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    gone = port_gone_;
    session_up_ = false;
    last_reconnect_reason_ = why;
  }
  if (gone) {
    if (!factory_) throw LinkError(named(why) + " (no factory to re-open the port)");
    stop_reader();
    {
      std::lock_guard<std::mutex> wlock(write_mutex_);
      transport_.reset();
    }
    // A USB adapter that was unplugged or reset needs a moment to re-enumerate.
    const Clock::time_point deadline = clock_->now() + options_.first_heartbeat_wait;
    for (;;) {
      try {
        std::unique_ptr<Transport> t = factory_();
        // A clock that changed would move time backwards, or stop it, under every wait.
        if (&t->clock() != clock_) throw std::logic_error("session: the re-opened " + t->describe() + " runs on another clock");
        std::lock_guard<std::mutex> wlock(write_mutex_);
        transport_ = std::move(t);
        name_ = transport_->describe();
        break;
      } catch (const LinkError& e) {
        if (clock_->now() >= deadline)
          throw LinkError(named(why) + "; re-opening failed: " + e.what());
        clock_->sleep_until(clock_->now() + milliseconds(100));
      }
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      port_gone_ = false;
      dead_ = false;
    }
    start_reader();
  }
  try {
    handshake(gone);
  } catch (const LinkError& e) {
    throw LinkError(std::string(e.what()) + " (re-handshaking after: " + why + ")");
  }
  std::lock_guard<std::mutex> lock(mutex_);
  ++reconnects_;
}

// --- state ---------------------------------------------------------------------------------------

const proto::Capabilities& Session::capabilities() const { return caps_; }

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
  s.retransmits = retransmits_;
  s.timeouts = timeouts_;
  s.board_restarts = board_restarts_;
  s.board_link_timeouts = board_link_timeouts_;
  s.board_bad_frames = board_bad_frames_;
  s.faults = faults_;
  s.heartbeats_rx = heartbeats_rx_;
  s.heartbeats_tx = heartbeats_tx_;
  s.last_rtt_ms = last_rtt_ms_;
  s.rtt_ms = rtt_.known() ? rtt_.srtt_ms() : 0.0;
  s.last_fault = last_fault_;
  s.last_reconnect_reason = last_reconnect_reason_;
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
