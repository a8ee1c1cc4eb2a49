// The session's request half: one request in flight, re-sent until answered, across re-handshakes.
#include "host/link/session.hpp"

namespace gaitlab::host {
namespace {

using std::chrono::milliseconds;

constexpr uint8_t kEstopReasonHost = 0;
// A request survives this many re-handshakes (a watchdog, a restart, a re-opened port, or copies
// that ran out) before its error is final. At 1 % byte loss each fails with p = 20 % (three
// HELLO/CAPABILITIES exchanges, 58 % lost each for a 6-joint Mega); three in a row, 0.8 %.
constexpr int kReconnectsPerRequest = 3;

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

std::string seq_text(const std::vector<uint8_t>& seqs) {
  return seqs.empty() ? std::string("?") : std::to_string(seqs.front());
}

}  // namespace

milliseconds Session::first_wait() const {
  return std::max(rtt_.timeout(options_.retransmit_timeout), backed_off_);
}

std::string Session::answer_text(const Pending& p) {
  if (p.ack) return std::string("an ACK (status ") + proto::status_name(p.ack->status) + ")";
  if (p.nack) return std::string("a NACK (status ") + proto::status_name(p.nack->status) + ")";
  if (p.sample) return "a SENSOR_SAMPLE";
  if (p.config) return "a CONFIG_VALUE";
  if (p.caps) return "a CAPABILITIES";
  return "nothing";
}

Session::Pending Session::exchange(const Encoder& encode, proto::MsgType type, Resend resend,
                                   milliseconds extra, proto::ConfigKey config_key,
                                   std::optional<int32_t> set_value) {
  Pending request;
  request.active = true;
  request.type = type;
  request.config_key = config_key;
  request.set_value = set_value;
  const std::string what = proto::msg_type_name(type);
  const Clock::time_point t_first = clock_->now();
  std::optional<uint8_t> seq;  // of the first copy; a JOINT_COMMAND keeps it
  bool armed = false;          // pending_ holds this request (a handshake replaces it)
  bool rehandshaken = false;
  int reconnects_left = options_.reconnect ? kReconnectsPerRequest : 0;
  int attempt = 0;  // copies sent since the last handshake, less one
  for (;;) {
    std::string why;
    {
      // A link that died since the last request is recovered below, within this one's budget.
      std::lock_guard<std::mutex> lock(mutex_);
      if (dead_) why = dead_reason_;
    }
    if (why.empty()) {
      try {
        const bool again = seq.has_value();
        const bool same = again && resend == Resend::SameSeq;
        (void)send_with(encode, same ? seq : std::nullopt, same ? proto::kFlagRetransmit : 0,
                        [&](uint8_t s) {
                          if (!armed) pending_ = request;
                          armed = true;
                          if (!pending_.has_seq(s)) pending_.seqs.push_back(s);
                          ++pending_.copies;
                          if (again) ++retransmits_;
                          if (!seq) seq = s;
                        },
                        type == proto::MsgType::JointCommand && !again);
      } catch (const LinkError& e) {
        // The write failed: the port is gone, and only re-opening it can help.
        std::lock_guard<std::mutex> lock(mutex_);
        port_gone_ = dead_ = true;
        dead_reason_ = why = e.what();
      }
    }
    if (why.empty()) {
      std::unique_lock<std::mutex> lock(mutex_);
      const milliseconds copy_wait = backoff_wait(attempt, first_wait(), options_.command_timeout);
      if (wait_answer(lock, clock_->now() + copy_wait + extra, true)) {
        pending_.active = false;
        const Pending got = pending_;
        if (!got.nack || got.nack->status != proto::Status::NoSession) {
          const double elapsed_ms = std::chrono::duration<double, std::milli>(clock_->now() - t_first).count();
          if (got.copies == 1 && !rehandshaken) {
            rtt_.add(std::max(0.0, elapsed_ms - double(extra.count())));
            backed_off_ = milliseconds(0);
          } else if (got.copies > 1) {
            // The round trip was at most the time since the first copy: start the next request
            // there (a link that got slower), but no higher (a link that merely lost a frame).
            const auto since_first = milliseconds(static_cast<long long>(elapsed_ms - double(extra.count())));
            backed_off_ = std::clamp(since_first, milliseconds(0), copy_wait);
          }
          if (got.sample) last_rtt_ms_ = elapsed_ms;
          return got;
        }
        why = no_session_reason("it answered " + what + " seq " + std::to_string(got.nack->ref_seq) +
                                " with no_session");
        mark_dead(why);
      } else if (dead_ || port_gone_) {
        why = dead_reason_;
      } else {
        ++timeouts_;
        if (attempt < options_.retransmits) {
          ++attempt;
          continue;
        }
        why = "no answer to " + what + " seq " + seq_text(pending_.seqs) + " in " +
              std::to_string(attempt + 1) + " copies over " +
              std::to_string(std::chrono::duration_cast<milliseconds>(clock_->now() - t_first).count()) + " ms";
      }
      pending_.active = false;
    }
    // Each try's reason is the first cause and how many tries failed, so the error that ends the
    // last try says the cause once instead of once per try.
    const std::string cause = why;
    for (int failed = 0;;) {
      if (reconnects_left == 0) throw LinkError(named(why));
      --reconnects_left;
      try {
        reconnect(why);
        break;
      } catch (const LinkError&) {
        // A refusal is final; a port that is still away (an unplug longer than one re-open
        // deadline) or a board still silent gets the next try.
        std::lock_guard<std::mutex> lock(mutex_);
        if (refused_ || (port_gone_ && !factory_) || reconnects_left == 0) throw;
        why = cause + " (re-opening failed " + std::to_string(++failed) + "x)";
      }
    }
    rehandshaken = true;
    armed = false;
    attempt = 0;
  }
}

void Session::idle(milliseconds d) {
  std::lock_guard<std::mutex> call(call_mutex_);
  const Clock::time_point until = clock_->now() + d;
  if (!lockstep_) {
    clock_->sleep_until(until);
    return;
  }
  std::unique_lock<std::mutex> lock(mutex_);
  (void)wait_for(lock, until, [] { return false; });
}

RobotSample Session::command(const proto::JointCommand& cmd) {
  if (cmd.count > proto::kMaxJoints)
    throw LinkError(name_ + ": JOINT_COMMAND with " + std::to_string(cmd.count) +
                    " joints (at most " + std::to_string(proto::kMaxJoints) + ")");
  std::lock_guard<std::mutex> call(call_mutex_);
  const Pending got = exchange(encoder_of(cmd), proto::MsgType::JointCommand, Resend::SameSeq,
                               milliseconds(cmd.duration_ms));
  if (got.sample) return to_robot_sample(*got.sample, caps_.accel_lsb_per_g);
  // Any NACK but no_session is an answer, not a dead link: no retry.
  if (got.nack)
    throw LinkError(name_ + ": board rejected JOINT_COMMAND seq " + seq_text(got.seqs) + ": " +
                    proto::status_name(got.nack->status));
  throw LinkError(name_ + ": board answered JOINT_COMMAND seq " + seq_text(got.seqs) + " with " +
                  answer_text(got) + ", not a SENSOR_SAMPLE");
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
  const proto::ClearEstop clear{};
  const Pending got = exchange(encoder_of(clear), proto::MsgType::ClearEstop, Resend::NewSeq, milliseconds(0));
  if (got.ack && got.ack->status == proto::Status::Ok) return;
  if (got.ack || got.nack)
    throw LinkError(name_ + ": board refused CLEAR_ESTOP: " +
                    proto::status_name(got.ack ? got.ack->status : got.nack->status));
  throw LinkError(name_ + ": board answered CLEAR_ESTOP with " + answer_text(got) + ", not an ACK");
}

proto::ConfigValue Session::config_request(const Encoder& encode, proto::MsgType type,
                                           proto::ConfigKey key, std::optional<int32_t> set_value) {
  std::lock_guard<std::mutex> call(call_mutex_);
  // CONFIG_VALUE carries no ref_seq: it is matched by key (and, for a set, by value).
  const Pending got = exchange(encode, type, Resend::NewSeq, milliseconds(0), key, set_value);
  const std::string what = std::string(proto::msg_type_name(type)) + " key " +
                           std::to_string(static_cast<int>(key));
  if (got.config) return *got.config;
  if (got.nack)
    throw LinkError(name_ + ": board refused " + what + ": " + proto::status_name(got.nack->status));
  throw LinkError(name_ + ": board answered " + what + " with " + answer_text(got) +
                  ", not a CONFIG_VALUE");
}

int32_t Session::config_get(proto::ConfigKey key) {
  const proto::ConfigGet get{key};
  const proto::ConfigValue v = config_request(encoder_of(get), proto::MsgType::ConfigGet, key, std::nullopt);
  if (v.status != proto::Status::Ok)
    throw LinkError(name_ + ": board refused CONFIG_GET key " + std::to_string(int(key)) + ": " +
                    proto::status_name(v.status));
  return v.value;
}

int32_t Session::config_set(proto::ConfigKey key, int32_t value) {
  const proto::ConfigSet set{key, value};
  const proto::ConfigValue v = config_request(encoder_of(set), proto::MsgType::ConfigSet, key, value);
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

}  // namespace gaitlab::host
