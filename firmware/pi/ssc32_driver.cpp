#include "firmware/pi/ssc32_driver.hpp"

#include <algorithm>

#include "firmware/pi/brat_config.hpp"

namespace gaitlab::pi {
namespace {

constexpr char kCr = '\r';
constexpr uint8_t kDone = '.';
constexpr uint8_t kMoving = '+';
constexpr int kQpScaleUs = 10;  // QP answers pulse / 10 in one byte

bool channel_ok(int ch) { return ch >= 0 && ch <= kMaxChannel; }

}  // namespace

const char* ssc32_status_name(Ssc32Status status) {
  switch (status) {
    case Ssc32Status::Ok: return "ok";
    case Ssc32Status::WriteFailed: return "write failed";
    case Ssc32Status::Timeout: return "no reply within the timeout";
    case Ssc32Status::Malformed: return "malformed reply";
    case Ssc32Status::BadRequest: return "bad request";
  }
  return "unknown";
}

Ssc32Driver::Ssc32Driver(ByteLink& link, std::chrono::milliseconds timeout)
    : link_(link), timeout_(timeout) {}

std::string Ssc32Driver::format_group_move(const std::vector<ChannelPulse>& pulses,
                                           uint16_t duration_ms) {
  std::string line;
  for (const ChannelPulse& p : pulses) {
    line += '#';
    line += std::to_string(p.channel);
    line += 'P';
    line += std::to_string(std::clamp(p.pulse_us, kMinPulseUs, kMaxPulseUs));
  }
  line += 'T';
  line += std::to_string(duration_ms);
  line += kCr;
  return line;
}

std::string Ssc32Driver::format_query_pulses(const std::vector<int>& channels) {
  std::string line;
  for (size_t i = 0; i < channels.size(); ++i) {
    if (i != 0) line += ' ';
    line += "QP ";
    line += std::to_string(channels[i]);
  }
  line += kCr;
  return line;
}

Ssc32Status Ssc32Driver::send(const std::string& line) {
  // Whatever is waiting now answers an earlier command that timed out: it must not be taken as the
  // reply to this one.
  link_.discard_input();
  const auto* data = reinterpret_cast<const uint8_t*>(line.data());
  return link_.write_all(data, line.size(), reply_deadline()) ? Ssc32Status::Ok
                                                              : Ssc32Status::WriteFailed;
}

Ssc32Status Ssc32Driver::version(std::string& out) {
  out.clear();
  if (const Ssc32Status s = send("VER\r"); s != Ssc32Status::Ok) return s;
  const auto deadline = reply_deadline();
  for (;;) {
    uint8_t b = 0;
    if (link_.read(&b, 1, deadline) != 1) return Ssc32Status::Timeout;
    if (b == kCr) break;
    if (b == '\n') continue;
    if (b < 0x20 || b > 0x7E || out.size() >= kMaxVersionLength) return Ssc32Status::Malformed;
    out += static_cast<char>(b);
  }
  return out.empty() ? Ssc32Status::Malformed : Ssc32Status::Ok;
}

Ssc32Status Ssc32Driver::move(const std::vector<ChannelPulse>& pulses, uint16_t duration_ms) {
  if (pulses.empty()) return Ssc32Status::BadRequest;
  for (const ChannelPulse& p : pulses) {
    if (!channel_ok(p.channel)) return Ssc32Status::BadRequest;
  }
  // The SSC-32 does not answer a move: success means the port took the line.
  return send(format_group_move(pulses, duration_ms));
}

Ssc32Status Ssc32Driver::busy(bool& moving) {
  if (const Ssc32Status s = send("Q\r"); s != Ssc32Status::Ok) return s;
  uint8_t b = 0;
  if (link_.read(&b, 1, reply_deadline()) != 1) return Ssc32Status::Timeout;
  if (b != kDone && b != kMoving) return Ssc32Status::Malformed;
  // Q answers one byte: more means the line is noisy, and the '.' may be noise as well.
  uint8_t extra = 0;
  if (link_.read(&extra, 1, SteadyClock::now()) != 0) return Ssc32Status::Malformed;
  moving = b == kMoving;
  return Ssc32Status::Ok;
}

Ssc32Status Ssc32Driver::read_pulses(const std::vector<int>& channels, std::vector<int>& pulses_us) {
  pulses_us.clear();
  if (channels.empty()) return Ssc32Status::BadRequest;
  if (!std::all_of(channels.begin(), channels.end(), channel_ok)) return Ssc32Status::BadRequest;
  if (const Ssc32Status s = send(format_query_pulses(channels)); s != Ssc32Status::Ok) return s;
  std::vector<uint8_t> reply(channels.size());
  if (link_.read(reply.data(), reply.size(), reply_deadline()) != reply.size()) {
    return Ssc32Status::Timeout;
  }
  // A reply longer than asked for is as wrong as a short one: a quick look for a stray byte.
  uint8_t extra = 0;
  if (link_.read(&extra, 1, SteadyClock::now()) != 0) return Ssc32Status::Malformed;
  for (uint8_t b : reply) {
    const int pulse = b * kQpScaleUs;
    if (pulse != 0 && (pulse < kMinPulseUs || pulse > kMaxPulseUs)) return Ssc32Status::Malformed;
    pulses_us.push_back(pulse);
  }
  return Ssc32Status::Ok;
}

Ssc32Status Ssc32Driver::hold(const std::vector<int>& channels) {
  std::vector<int> pulses;
  if (const Ssc32Status s = read_pulses(channels, pulses); s != Ssc32Status::Ok) return s;
  std::vector<ChannelPulse> group;
  for (size_t i = 0; i < channels.size(); ++i) {
    if (pulses[i] != 0) group.push_back({channels[i], pulses[i]});
  }
  if (group.empty()) return Ssc32Status::Ok;
  return move(group, 0);
}

}  // namespace gaitlab::pi
