#include "firmware/pi/fakes/fake_ssc32.hpp"

#include <cctype>
#include <cstdlib>

namespace gaitlab::pi {
namespace {

// Upper-case, spaces and the CR removed: the controller ignores both case and spaces.
std::string normalise(const std::string& line) {
  std::string s;
  for (char c : line) {
    if (c == ' ' || c == '\r' || c == '\n') continue;
    s += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  }
  return s;
}

// Reads a decimal number at s[i]; -1 when there is none.
int number_at(const std::string& s, size_t& i) {
  if (i >= s.size() || !std::isdigit(static_cast<unsigned char>(s[i]))) return -1;
  int v = 0;
  while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) v = v * 10 + (s[i++] - '0');
  return v;
}

}  // namespace

std::string FakeSsc32::operator()(const std::string& line) {
  const std::string s = normalise(line);
  if (s == "VER") return std::string(kVersion) + "\r";
  if (s == "Q") {
    if (busy_polls_ > 0) {
      --busy_polls_;
      return "+";
    }
    return ".";
  }
  if (s.rfind("QP", 0) == 0) {
    std::string reply;
    size_t i = 0;
    while (i + 1 < s.size() && s[i] == 'Q' && s[i + 1] == 'P') {
      i += 2;
      const int ch = number_at(s, i);
      if (ch < 0 || ch >= static_cast<int>(pulses_.size())) return "";
      reply += static_cast<char>(pulses_[static_cast<size_t>(ch)] / 10);
    }
    return reply;
  }
  if (!s.empty() && s[0] == '#') {
    std::array<int, 32> next = pulses_;
    size_t i = 0;
    while (i < s.size()) {
      if (s[i] == '#') {
        ++i;
        const int ch = number_at(s, i);
        if (ch < 0 || ch >= static_cast<int>(pulses_.size()) || i >= s.size() || s[i] != 'P') return "";
        ++i;
        const int pw = number_at(s, i);
        if (pw < 0) return "";
        next[static_cast<size_t>(ch)] = pw < 500 ? 500 : (pw > 2500 ? 2500 : pw);
      } else if (s[i] == 'T' || s[i] == 'S') {
        ++i;
        if (number_at(s, i) < 0) return "";
      } else {
        return "";
      }
    }
    pulses_ = next;
    ++group_moves_;
  }
  return "";
}

}  // namespace gaitlab::pi
