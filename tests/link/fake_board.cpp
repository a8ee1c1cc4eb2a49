#include "fake_board.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>

#include "common/hmac_sha256.hpp"

namespace gaitlab::test {

namespace proto = gaitlab::proto;

FakeBoard::FakeBoard(const BoardScript& script, Send send) : script_(script), send_(std::move(send)) {}

template <typename T>
void FakeBoard::send(const T& msg) {
  uint8_t buf[proto::kMaxWireFrame];
  const size_t n = tx_.write(msg, buf, sizeof buf);
  send_(buf, n);
}

void FakeBoard::send_fault(proto::FaultCode code) { send(proto::Fault{code, 0}); }

void FakeBoard::end_session(bool restart) {
  session_ = false;
  if (restart) start_ = now_;
}

std::vector<FakeBoard::CommandSeen> FakeBoard::commands_seen() const {
  std::lock_guard<std::mutex> lock(seen_mutex_);
  return seen_;
}

std::vector<FakeBoard::TimePoint> FakeBoard::host_heartbeat_times() const {
  std::lock_guard<std::mutex> lock(seen_mutex_);
  return heartbeat_times_;
}

void FakeBoard::receive(const uint8_t* data, size_t len, TimePoint now) {
  now_ = now;
  for (size_t i = 0; i < len; ++i)
    if (rx_.push(data[i])) handle(rx_.frame(), now);
}

void FakeBoard::tick(TimePoint now) {
  now_ = now;
  if (!started_) {
    started_ = true;
    start_ = next_heartbeat_ = now;
  }
  if (session_) {
    const long long gap = std::chrono::duration_cast<std::chrono::milliseconds>(now - last_host_frame_).count();
    if (gap > longest_host_gap_ms) longest_host_gap_ms = gap;
  }
  if (script_.heartbeats && !mute_heartbeats && now >= next_heartbeat_) {
    proto::Heartbeat hb{};
    hb.state = session_ ? proto::NodeState::Ready : proto::NodeState::NoSession;
    hb.bad_frames = rx_.counters().bad_frames();
    hb.uptime_ms = static_cast<uint32_t>(std::chrono::duration_cast<std::chrono::milliseconds>(now - start_).count());
    hb.challenge = script_.secret.empty() ? 0 : challenge_;
    send(hb);
    last_heartbeat_at_ = now;
    next_heartbeat_ = now + script_.heartbeat_period;
  }
}

void FakeBoard::handle(const proto::Frame& frame, TimePoint now) {
  last_host_frame_ = now;
  switch (frame.header.type) {
    case proto::MsgType::Hello: {
      proto::Hello hello{};
      if (!proto::decode_frame(frame, hello)) return;
      ++hellos;
      if (script_.hello == HelloReply::Silent) return;
      if (script_.hello == HelloReply::VersionNack) {
        send(proto::Nack{frame.header.seq, proto::MsgType::Hello, proto::Status::VersionMismatch,
                         script_.nack_version, hello.protocol_version, script_.nack_schema,
                         hello.schema_hash, 0, 0});
        return;
      }
      if (script_.hello == HelloReply::Ack) {
        send(proto::Ack{frame.header.seq, proto::MsgType::Hello, proto::Status::Ok});
        return;
      }
      if (script_.owner_addr != 0 && !(hello.flags & proto::kHelloTakeOver)) {
        ++refused_hellos;
        send(proto::Nack{frame.header.seq, proto::MsgType::Hello, proto::Status::InUse, 0, 0, 0, 0,
                         script_.owner_addr, script_.owner_port});
        return;
      }
      if (!script_.secret.empty()) {
        uint8_t expected[proto::kHelloAuthSize];
        hello_auth(reinterpret_cast<const uint8_t*>(script_.secret.data()), script_.secret.size(),
                   challenge_, hello.nonce, expected);
        if (!std::equal(expected, expected + sizeof expected, hello.auth)) {
          ++refused_hellos;
          send(proto::Nack{frame.header.seq, proto::MsgType::Hello, proto::Status::Unauthorized, 0, 0,
                           0, 0, 0, 0});
          return;
        }
        ++challenge_;  // each answer spends the challenge: a recorded HELLO cannot be replayed
      }
      proto::Capabilities caps{};
      caps.protocol_version = proto::kProtocolVersion;
      caps.schema_hash = proto::kSchemaHash;
      caps.robot = proto::RobotKind::Mega;
      caps.fw_major = 1;
      caps.fw_minor = 4;
      caps.sensor = proto::SensorKind::Adxl345;
      caps.accel_lsb_per_g = 256;
      caps.heartbeat_timeout_ms = script_.heartbeat_timeout_ms;
      caps.nonce_echo = script_.hello == HelloReply::WrongNonce ? hello.nonce ^ 0x5a5a5a5au : hello.nonce;
      caps.joint_count = 4;
      for (uint8_t j = 0; j < 4; ++j) caps.joints[j] = {proto::JointKind::StepperSteps, -1024, 1024};
      send(caps);
      session_ = true;
      return;
    }
    case proto::MsgType::Heartbeat: {
      ++host_heartbeats;
      std::lock_guard<std::mutex> lock(seen_mutex_);
      heartbeat_times_.push_back(now);
      return;
    }
    case proto::MsgType::JointCommand: {
      proto::JointCommand cmd{};
      if (!proto::decode_frame(frame, cmd)) return;
      ++commands;
      {
        std::lock_guard<std::mutex> lock(seen_mutex_);
        seen_.push_back({frame.header.seq, frame.header.flags, hellos.load(), now});
      }
      if (!session_) {
        send(proto::Nack{frame.header.seq, proto::MsgType::JointCommand, proto::Status::NoSession,
                         0, 0, 0, 0, 0, 0});
        return;
      }
      if (cmd.count == 0) {
        send(proto::Nack{frame.header.seq, proto::MsgType::JointCommand,
                         proto::Status::BadJointCount, 0, 0, 0, 0, 0, 0});
        return;
      }
      proto::SensorSample s{};
      s.accel_raw[2] = 256;  // 1 g down
      s.accel_lsb_per_g = 256;
      s.joint_count = cmd.count;
      // Protocol v2: a retransmitted copy of the command last executed is answered, not re-run.
      const bool duplicate = (frame.header.flags & proto::kFlagRetransmit) && executed_any_ &&
                             frame.header.seq == last_executed_seq_;
      if (duplicate) {
        ++duplicates_answered;
      } else {
        ++moves;
        executed_any_ = true;
        last_executed_seq_ = frame.header.seq;
        for (uint8_t j = 0; j < cmd.count; ++j)
          positions_[j] = static_cast<int16_t>(
              cmd.mode == proto::CommandMode::RelativeSteps ? positions_[j] + cmd.targets[j] : cmd.targets[j]);
      }
      for (uint8_t j = 0; j < cmd.count; ++j) s.positions[j] = positions_[j];
      s.flags = duplicate ? 0 : proto::kSampleMoved;
      if (script_.stale_sample_first) {
        proto::SensorSample stale = s;
        stale.sample_counter = 999;
        stale.command_seq = static_cast<uint8_t>(frame.header.seq + 1);
        send(stale);
      }
      if (script_.garbage_before_sample) {
        const uint8_t garbage[] = {0x05, 0xde, 0xad, 0xbe, 0x00, 0x41, 0x42, 0x00, 0xff, 0x13, 0x37};
        send_(garbage, sizeof garbage);
        const uint8_t end[] = {0x00};
        send_(end, 1);
      }
      s.sample_counter = ++sample_counter_;
      s.device_time_us = sample_counter_ * 10000u;
      s.command_seq = frame.header.seq;
      send(s);
      return;
    }
    case proto::MsgType::ConfigGet: {
      proto::ConfigGet get{};
      if (!proto::decode_frame(frame, get)) return;
      const bool known = get.key == proto::ConfigKey::HeartbeatTimeoutMs;
      send(proto::ConfigValue{get.key, known ? proto::Status::Ok : proto::Status::UnknownKey,
                              known ? int32_t(script_.heartbeat_timeout_ms) : 0});
      return;
    }
    case proto::MsgType::ConfigSet: {
      proto::ConfigSet set{};
      if (!proto::decode_frame(frame, set)) return;
      if (script_.config_set == ConfigSetReply::Ack) {
        send(proto::Ack{frame.header.seq, proto::MsgType::ConfigSet, proto::Status::Ok});
        return;
      }
      const bool ok = set.key == proto::ConfigKey::HeartbeatTimeoutMs && set.value >= 50 &&
                      set.value <= 5000;
      if (ok) script_.heartbeat_timeout_ms = static_cast<uint16_t>(set.value);
      send(proto::ConfigValue{set.key, ok ? proto::Status::Ok : proto::Status::BadValue,
                              int32_t(script_.heartbeat_timeout_ms)});
      return;
    }
    case proto::MsgType::Estop:
      ++estops;
      return;
    case proto::MsgType::ClearEstop:
      ++clear_estops;
      if (!session_) {
        send(proto::Nack{frame.header.seq, proto::MsgType::ClearEstop, proto::Status::NoSession, 0,
                         0, 0, 0, 0, 0});
        return;
      }
      send(proto::Ack{frame.header.seq, proto::MsgType::ClearEstop, proto::Status::Ok});
      return;
    default:
      return;
  }
}

// --- FdBoard ---------------------------------------------------------------------------------------

FdBoard::FdBoard(int fd, bool is_socket, const BoardScript& script)
    : fd_(fd), is_socket_(is_socket),
      board_(script, [this](const uint8_t* data, size_t len) { send_bytes(data, len); }),
      thread_([this] { run(); }) {}

FdBoard::~FdBoard() {
  stop_ = true;
  thread_.join();
}

void FdBoard::send_bytes(const uint8_t* data, size_t len) {
  size_t done = 0;
  while (done < len) {
    const ssize_t n = is_socket_ ? ::send(fd_, data + done, len - done, MSG_NOSIGNAL)
                                 : ::write(fd_, data + done, len - done);
    if (n <= 0) return;  // the host went away; the test's assertions will say so
    done += static_cast<size_t>(n);
  }
}

void FdBoard::send_fault(proto::FaultCode code) {
  std::lock_guard<std::mutex> lock(mutex_);
  board_.send_fault(code);
}

void FdBoard::run() {
  uint8_t buf[256];
  while (!stop_) {
    pollfd p{fd_, POLLIN, 0};
    const bool readable = ::poll(&p, 1, 5) > 0 && (p.revents & POLLIN);
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = std::chrono::steady_clock::now();
    if (readable) {
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n > 0) board_.receive(buf, static_cast<size_t>(n), now);
    }
    board_.tick(now);
  }
}

}  // namespace gaitlab::test
