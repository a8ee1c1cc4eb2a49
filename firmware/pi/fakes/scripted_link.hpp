#pragma once
// An in-memory ByteLink: every CR-terminated line written is recorded and handed to a responder
// whose answer becomes readable. The self-test and the unit tests drive the SSC-32 driver with it;
// a responder that answers nothing is a silent controller (reads then wait out their deadline).
#include <deque>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "firmware/pi/byte_link.hpp"

namespace gaitlab::pi {

class ScriptedLink final : public ByteLink {
 public:
  using Responder = std::function<std::string(const std::string& line)>;

  ScriptedLink() = default;
  explicit ScriptedLink(Responder responder) : responder_(std::move(responder)) {}

  // Answers, in order, for the next lines that the responder does not handle (the default script).
  void script(std::string reply) { scripted_.push_back(std::move(reply)); }
  void set_responder(Responder r) { responder_ = std::move(r); }
  void set_write_fails(bool fails) { write_fails_ = fails; }
  // Bytes that arrive without being asked for (a late reply), readable before the next command.
  void inject(const std::string& bytes) { rx_.insert(rx_.end(), bytes.begin(), bytes.end()); }

  // Every complete line written, CR included, oldest first.
  const std::vector<std::string>& lines() const { return lines_; }
  void clear_lines() { lines_.clear(); }

  bool write_all(const uint8_t* data, size_t len, SteadyClock::time_point) override {
    if (write_fails_) return false;
    for (size_t i = 0; i < len; ++i) {
      partial_ += static_cast<char>(data[i]);
      if (data[i] != '\r') continue;
      lines_.push_back(partial_);
      std::string reply;
      if (responder_) {
        reply = responder_(partial_);
      } else if (!scripted_.empty()) {
        reply = scripted_.front();
        scripted_.pop_front();
      }
      rx_.insert(rx_.end(), reply.begin(), reply.end());
      partial_.clear();
    }
    return true;
  }

  size_t read(uint8_t* out, size_t n, SteadyClock::time_point deadline) override {
    size_t got = 0;
    while (got < n && !rx_.empty()) {
      out[got++] = rx_.front();
      rx_.pop_front();
    }
    // Nobody else can add bytes while we wait: a short reply stays short, as on a real port once
    // its deadline passes.
    if (got < n) std::this_thread::sleep_until(deadline);
    return got;
  }

  void discard_input() override { rx_.clear(); }

 private:
  Responder responder_;
  std::deque<std::string> scripted_;
  std::deque<uint8_t> rx_;
  std::string partial_;
  std::vector<std::string> lines_;
  bool write_fails_ = false;
};

}  // namespace gaitlab::pi
