// The SSC-32 driver (firmware/pi/ssc32_driver.*) against a controller that answers anything: the
// input is a script of commands (VER, Q, QP, hold), each with the bytes the "controller" sends back
// and stale bytes left on the line before it. Nothing waits: the fake link hands over what it has
// and a read past that returns short at once, which is what a real port does at its deadline.
// Beyond "no crash": an Ok result says exactly what the reply said and nothing the reply could not
// say (a pulse outside 500..2500, a version with control bytes), stale bytes never change a result,
// and every line the driver writes is one printable command ending in CR.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "firmware/pi/brat_config.hpp"
#include "firmware/pi/ssc32_driver.hpp"
#include "tests/fuzz/fuzz_check.hpp"

namespace {

namespace pi = gaitlab::pi;
using gaitlab::fuzz::Cursor;
using pi::Ssc32Status;

// A controller whose answer to the next line is set in advance; the line's writes are recorded.
class ReplyLink final : public pi::ByteLink {
 public:
  void set_reply(std::string reply) { reply_ = std::move(reply); }
  void inject(const std::string& stale) { rx_ += stale; }
  void set_write_fails(bool fails) { write_fails_ = fails; }
  const std::vector<std::string>& lines() const { return lines_; }

  bool write_all(const uint8_t* data, size_t len, pi::SteadyClock::time_point) override {
    if (write_fails_) return false;
    std::string line(reinterpret_cast<const char*>(data), len);
    GAITLAB_FUZZ_CHECK(!line.empty() && line.back() == '\r');
    GAITLAB_FUZZ_CHECK(std::count(line.begin(), line.end(), '\r') == 1);
    for (char c : line) GAITLAB_FUZZ_CHECK(c == '\r' || (c >= 0x20 && c <= 0x7E));
    lines_.push_back(std::move(line));
    rx_ += reply_;
    reply_.clear();  // the SSC-32 answers once; a second line (hold's move) gets nothing
    return true;
  }
  size_t read(uint8_t* out, size_t n, pi::SteadyClock::time_point) override {
    const size_t got = std::min(n, rx_.size());
    std::copy_n(rx_.begin(), got, out);
    rx_.erase(0, got);
    return got;
  }
  void discard_input() override { rx_.clear(); }

 private:
  std::string reply_;
  std::string rx_;
  std::vector<std::string> lines_;
  bool write_fails_ = false;
};

// One command's outcome, compared between a clean line and one with stale bytes on it.
struct Outcome {
  Ssc32Status status = Ssc32Status::Ok;
  std::string text;
  std::vector<int> values;
  std::vector<std::string> lines;
  bool operator==(const Outcome&) const = default;
};

std::string take(Cursor& in, size_t n) {
  std::string s(n, '\0');
  s.resize(in.bytes(reinterpret_cast<uint8_t*>(s.data()), n));
  return s;
}

bool pulse_ok(int us) { return us == 0 || (us >= pi::kMinPulseUs && us <= pi::kMaxPulseUs); }

Outcome run(uint8_t op, const std::vector<int>& channels, const std::string& reply,
            const std::string& stale, bool write_fails) {
  ReplyLink link;
  link.inject(stale);
  link.set_reply(reply);
  link.set_write_fails(write_fails);
  pi::Ssc32Driver driver(link);
  Outcome o;
  switch (op) {
    case 0:
      o.status = driver.version(o.text);
      if (o.status == Ssc32Status::Ok) {
        GAITLAB_FUZZ_CHECK(!o.text.empty() && o.text.size() <= pi::Ssc32Driver::kMaxVersionLength);
        for (char c : o.text) GAITLAB_FUZZ_CHECK(c >= 0x20 && c <= 0x7E);
        std::string expect = reply.substr(0, reply.find('\r'));
        expect.erase(std::remove(expect.begin(), expect.end(), '\n'), expect.end());
        GAITLAB_FUZZ_CHECK(o.text == expect);
      }
      break;
    case 1: {
      bool moving = false;
      o.status = driver.busy(moving);
      if (o.status == Ssc32Status::Ok) {
        GAITLAB_FUZZ_CHECK(reply == "+" || reply == ".");
        GAITLAB_FUZZ_CHECK(moving == (reply == "+"));
      }
      o.values.push_back(moving);
      break;
    }
    case 2:
      o.status = driver.read_pulses(channels, o.values);
      if (o.status == Ssc32Status::Ok) {
        GAITLAB_FUZZ_CHECK(reply.size() == channels.size() && o.values.size() == channels.size());
        for (size_t i = 0; i < channels.size(); ++i) {
          GAITLAB_FUZZ_CHECK(pulse_ok(o.values[i]));
          GAITLAB_FUZZ_CHECK(o.values[i] == static_cast<uint8_t>(reply[i]) * 10);
        }
      }
      break;
    case 3:
      o.status = driver.hold(channels);
      if (o.status == Ssc32Status::Ok) {
        // QP, then one move of exactly the driven channels to the pulses they read back.
        std::vector<pi::ChannelPulse> group;
        for (size_t i = 0; i < channels.size() && i < reply.size(); ++i) {
          const int us = static_cast<uint8_t>(reply[i]) * 10;
          if (us != 0) group.push_back({channels[i], us});
        }
        GAITLAB_FUZZ_CHECK(link.lines().size() == (group.empty() ? 1u : 2u));
        if (!group.empty()) {
          GAITLAB_FUZZ_CHECK(link.lines()[1] == pi::Ssc32Driver::format_group_move(group, 0));
        }
      }
      break;
  }
  const bool bad_channel = std::any_of(channels.begin(), channels.end(),
                                       [](int ch) { return ch < 0 || ch > pi::kMaxChannel; });
  if (op >= 2 && bad_channel) {
    GAITLAB_FUZZ_CHECK(o.status == Ssc32Status::BadRequest && link.lines().empty());
  }
  if (write_fails) GAITLAB_FUZZ_CHECK(o.status != Ssc32Status::Ok);
  o.lines = link.lines();
  return o;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Cursor in(data, size);
  while (!in.done()) {
    const uint8_t head = in.u8();
    const uint8_t op = head % 4;
    const bool write_fails = (head & 0x80) != 0;
    std::vector<int> channels(in.u8() % 9);  // none is a bad request too
    for (int& ch : channels) ch = in.u8() % 40;
    const std::string stale = take(in, in.u8() % 16);
    const std::string reply = take(in, in.u8());
    const Outcome clean = run(op, channels, reply, "", write_fails);
    const Outcome dirty = run(op, channels, reply, stale, write_fails);
    GAITLAB_FUZZ_CHECK(clean == dirty);
  }
  return 0;
}
