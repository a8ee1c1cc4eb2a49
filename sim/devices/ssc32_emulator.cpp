#include "sim/devices/ssc32_emulator.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

namespace gaitlab::sim {
namespace {

constexpr uint8_t kCr = 13;
constexpr uint8_t kLf = 10;
constexpr uint8_t kEsc = 27;
// More digits than any pulse, speed or time the controller takes: the number is garbage, not huge.
constexpr size_t kMaxDigits = 6;

bool is_digit(char c) { return c >= '0' && c <= '9'; }

// Reads an unsigned decimal at pos (moving pos past every digit, even a too-long run) so that one bad
// number never shifts the parse of the rest of the line.
std::optional<long> parse_number(const std::string& s, size_t& pos) {
  const size_t begin = pos;
  long value = 0;
  while (pos < s.size() && is_digit(s[pos])) {
    if (pos - begin < kMaxDigits) value = value * 10 + (s[pos] - '0');
    ++pos;
  }
  if (pos == begin || pos - begin > kMaxDigits) return std::nullopt;
  return value;
}

bool starts_with(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

// Line noise tends to read as all-ones bytes; 0xFF is also no valid Q status, QP pulse (2550 us is
// beyond 2500) or version character.
constexpr uint8_t kJunk = 0xFF;

}  // namespace

const char* ssc32_reply_fault_name(Ssc32ReplyFault fault) {
  switch (fault) {
    case Ssc32ReplyFault::None: return "none";
    case Ssc32ReplyFault::Garbled: return "garbled";
    case Ssc32ReplyFault::Short: return "short";
    case Ssc32ReplyFault::Extra: return "extra";
  }
  return "unknown";
}

std::optional<Ssc32ReplyFault> parse_ssc32_reply_fault(std::string_view name) {
  for (Ssc32ReplyFault f : {Ssc32ReplyFault::None, Ssc32ReplyFault::Garbled, Ssc32ReplyFault::Short,
                            Ssc32ReplyFault::Extra}) {
    if (name == ssc32_reply_fault_name(f)) return f;
  }
  return std::nullopt;
}

Ssc32Emulator::Ssc32Emulator(std::string version) : version_(std::move(version)) {}

void Ssc32Emulator::receive(const uint8_t* data, size_t len) {
  for (size_t i = 0; i < len; ++i) {
    const uint8_t b = data[i];
    if (b == kCr) {
      if (line_overflow_) {
        ++lines_ignored_;
      } else if (!line_.empty()) {
        execute(line_);
      }
      line_.clear();
      line_overflow_ = false;
    } else if (b == kEsc) {
      line_.clear();
      line_overflow_ = false;
    } else if (b == kLf || b == ' ') {
      // The manual: LF is ignored and spaces may appear anywhere.
    } else if (line_.size() >= kMaxLineChars) {
      line_overflow_ = true;
    } else {
      const char c = static_cast<char>(b);
      line_.push_back(c >= 'a' && c <= 'z' ? static_cast<char>(c - 'a' + 'A') : c);
    }
  }
}

std::vector<uint8_t> Ssc32Emulator::take_output() {
  std::vector<uint8_t> out;
  out.swap(out_);
  return out;
}

void Ssc32Emulator::advance(double seconds) {
  if (seconds > 0.0) now_s_ += seconds;
}

double Ssc32Emulator::pulse_us(int channel) const {
  if (channel < 0 || channel >= kChannels) return 0.0;
  const Channel& c = channels_[static_cast<size_t>(channel)];
  return c.ever_set ? current(c) : 0.0;
}

bool Ssc32Emulator::moving() const { return now_s_ < group_end_s_; }

double Ssc32Emulator::current(const Channel& c) const {
  const double elapsed_s = now_s_ - c.start_s;
  if (c.duration_s <= 0.0 || elapsed_s >= c.duration_s) return c.to_us;
  return c.from_us + (c.to_us - c.from_us) * (elapsed_s / c.duration_s);
}

void Ssc32Emulator::reply(std::vector<uint8_t> answer, bool ends_with_cr) {
  switch (reply_fault_) {
    case Ssc32ReplyFault::None:
      break;
    case Ssc32ReplyFault::Garbled:
      // Same length, so a reader that only counts bytes is fooled; the CR stays a CR.
      for (size_t i = 0; i + (ends_with_cr ? 1 : 0) < answer.size(); ++i) {
        answer[i] = ends_with_cr ? static_cast<uint8_t>(answer[i] | 0x80) : kJunk;
      }
      break;
    case Ssc32ReplyFault::Short:
      if (!answer.empty()) answer.pop_back();
      break;
    case Ssc32ReplyFault::Extra:
      answer.push_back(kJunk);
      answer.push_back(0x00);
      break;
  }
  if (reply_fault_ != Ssc32ReplyFault::None) ++replies_faulted_;
  out_.insert(out_.end(), answer.begin(), answer.end());
}

void Ssc32Emulator::execute(const std::string& line) {
  bool done = false;
  if (line == "VER") {
    std::vector<uint8_t> text(version_.begin(), version_.end());
    text.push_back(kCr);
    reply(std::move(text), true);
    done = true;
  } else if (line == "Q") {
    reply({static_cast<uint8_t>(moving() ? '+' : '.')}, false);
    done = true;
  } else if (starts_with(line, "QP")) {
    done = execute_query_pulse(line);
  } else if (starts_with(line, "STOP")) {
    done = execute_stop(line);
  } else if (line[0] == '#' || line[0] == 'T') {
    done = execute_move(line);
  }
  if (done) {
    ++lines_executed_;
  } else {
    ++lines_ignored_;
  }
}

// "QP0QP1QP2" (spaces already gone): one byte per valid channel, in order.
bool Ssc32Emulator::execute_query_pulse(const std::string& line) {
  std::vector<uint8_t> answer;
  size_t pos = 0;
  while (pos < line.size()) {
    if (line.compare(pos, 2, "QP") != 0) break;
    pos += 2;
    const std::optional<long> ch = parse_number(line, pos);
    if (!ch || *ch >= kChannels) continue;
    const double p = pulse_us(static_cast<int>(*ch));
    answer.push_back(static_cast<uint8_t>(std::lround(p / 10.0)));
  }
  if (answer.empty()) return false;
  // The whole line is one reply: a short answer is one byte fewer than the line asked for.
  reply(std::move(answer), false);
  return true;
}

// "STOP<ch>": the channel holds the pulse it has reached; the group's Q status follows the others.
bool Ssc32Emulator::execute_stop(const std::string& line) {
  size_t pos = 4;
  const std::optional<long> ch = parse_number(line, pos);
  if (!ch || *ch >= kChannels || pos != line.size()) return false;
  Channel& c = channels_[static_cast<size_t>(*ch)];
  if (c.ever_set) {
    const double here = current(c);
    c.from_us = here;
    c.to_us = here;
    c.duration_s = 0.0;
  }
  return true;
}

bool Ssc32Emulator::execute_move(const std::string& line) {
  struct Servo {
    long channel = -1;
    bool valid = true;
    std::optional<long> pulse_us;
    std::optional<long> speed_us_per_s;
  };
  std::vector<Servo> servos;
  std::optional<long> time_ms;

  size_t pos = 0;
  while (pos < line.size()) {
    const char key = line[pos++];
    const std::optional<long> value = parse_number(line, pos);
    Servo* servo = servos.empty() ? nullptr : &servos.back();
    switch (key) {
      case '#':
        servos.push_back(Servo{});
        servos.back().channel = value.value_or(-1);
        servos.back().valid = value.has_value() && *value < kChannels;
        break;
      case 'P':
        if (servo && value) {
          servo->pulse_us = value;
        } else if (servo) {
          servo->valid = false;
        }
        break;
      case 'S':
        if (servo && value) {
          servo->speed_us_per_s = value;
        } else if (servo) {
          servo->valid = false;
        }
        break;
      case 'T':
        if (value) time_ms = value;
        break;
      default:
        // Unknown letters (and stray digits after them) spoil only the servo they belong to.
        if (servo) servo->valid = false;
        break;
    }
  }

  double duration_s = time_ms ? static_cast<double>(*time_ms) / 1000.0 : 0.0;
  struct Target {
    size_t channel;
    double from_us;
    double to_us;
  };
  std::vector<Target> targets;
  for (const Servo& s : servos) {
    if (!s.valid || !s.pulse_us) continue;
    const size_t ch = static_cast<size_t>(s.channel);
    const double to_us = static_cast<double>(std::clamp<long>(*s.pulse_us, kMinPulseUs, kMaxPulseUs));
    // A channel that never had a pulse has nowhere to move from: its first pulse starts at once.
    const double from_us = channels_[ch].ever_set ? current(channels_[ch]) : to_us;
    if (s.speed_us_per_s && *s.speed_us_per_s > 0) {
      duration_s = std::max(duration_s, std::fabs(to_us - from_us) / static_cast<double>(*s.speed_us_per_s));
    }
    targets.push_back(Target{ch, from_us, to_us});
  }
  if (targets.empty()) return false;

  for (const Target& t : targets) {
    Channel& c = channels_[t.channel];
    c.from_us = t.from_us;
    c.to_us = t.to_us;
    c.start_s = now_s_;
    c.duration_s = duration_s;
    c.ever_set = true;
  }
  group_end_s_ = now_s_ + duration_s;
  return true;
}

}  // namespace gaitlab::sim
