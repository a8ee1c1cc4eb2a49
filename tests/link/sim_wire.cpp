#include "sim_wire.hpp"

#include <algorithm>

namespace gaitlab::test {

using host::Clock;
using std::chrono::milliseconds;

void SimWire::Splitter::push(const uint8_t* data, size_t len, LinkFaults& faults, bool to_board,
                             Clock::time_point now, std::deque<Chunk>& out) {
  for (size_t i = 0; i < len; ++i) {
    partial_.push_back(data[i]);
    const bool framed = probe_.push(data[i]);
    if (data[i] != proto::kDelimiter) continue;
    std::lock_guard<std::mutex> lock(faults.mutex);
    const LinkFaults::Rule& rule = to_board ? faults.to_board : faults.to_host;
    if (framed && rule && rule(probe_.frame())) {
      ++(to_board ? faults.dropped_to_board : faults.dropped_to_host);
    } else {
      last_due_ = std::max(last_due_, now + faults.delay);
      out.push_back({last_due_, partial_});
      if (framed && !to_board && faults.twice_to_host && faults.twice_to_host(probe_.frame()))
        out.push_back({last_due_, partial_});
    }
    partial_.clear();
  }
}

// The session's end of the wire; gone once the wire is unplugged (a later open() is a new port).
class SimWire::Port final : public host::Transport {
 public:
  Port(SimWire& wire, int generation) : wire_(wire), generation_(generation) {}
  void write(const uint8_t* data, size_t len) override {
    check();
    wire_.host_write(data, len);
  }
  size_t read_some(uint8_t* buf, size_t cap, milliseconds timeout) override {
    check();
    return wire_.host_read(buf, cap, timeout);
  }
  std::string describe() const override { return wire_.name_; }
  host::Clock& clock() override { return wire_.clock_; }

 private:
  void check() const {
    if (!wire_.plugged_ || wire_.generation_ != generation_) throw host::LinkError(wire_.name_ + ": port gone");
  }
  SimWire& wire_;
  int generation_;
};

SimWire::SimWire(host::SimClock& clock, std::shared_ptr<LinkFaults> faults, std::string name)
    : clock_(clock), faults_(std::move(faults)), name_(std::move(name)) {}

std::unique_ptr<host::Transport> SimWire::open() {
  if (!plugged_) throw host::LinkError("cannot open " + name_ + ": no such port");
  return std::make_unique<Port>(*this, generation_);
}

void SimWire::unplug() {
  plugged_ = false;
  ++generation_;
  to_device_.clear();
  to_host_.clear();
}

void SimWire::to_host(const uint8_t* data, size_t len) {
  if (plugged_) host_bound_.push(data, len, *faults_, false, clock_.now(), to_host_);
}

void SimWire::host_write(const uint8_t* data, size_t len) {
  device_bound_.push(data, len, *faults_, true, clock_.now(), to_device_);
}

void SimWire::deliver_to_device() {
  const Clock::time_point now = clock_.now();
  while (!to_device_.empty() && to_device_.front().due <= now) {
    const Chunk c = std::move(to_device_.front());
    to_device_.pop_front();
    if (device_) device_->receive(c.bytes.data(), c.bytes.size(), now);
  }
  if (device_) device_->tick(now);
}

size_t SimWire::host_read(uint8_t* buf, size_t cap, milliseconds timeout) {
  const Clock::time_point deadline = clock_.now() + timeout;
  for (;;) {
    deliver_to_device();
    const Clock::time_point now = clock_.now();
    size_t n = 0;
    while (!to_host_.empty() && to_host_.front().due <= now && n < cap) {
      Chunk& c = to_host_.front();
      const size_t take = std::min(cap - n, c.bytes.size());
      std::copy_n(c.bytes.begin(), take, buf + n);
      c.bytes.erase(c.bytes.begin(), c.bytes.begin() + static_cast<std::ptrdiff_t>(take));
      n += take;
      if (c.bytes.empty()) to_host_.pop_front();
    }
    if (n != 0 || now >= deadline) return n;
    clock_.advance_to(std::min(deadline, now + milliseconds(1)));
  }
}

LinkFaults::Rule lose_first(proto::MsgType type, int n, std::function<bool(const proto::Frame&)> also) {
  auto left = std::make_shared<int>(n);
  return [=](const proto::Frame& f) {
    if (f.header.type != type || *left <= 0 || (also && !also(f))) return false;
    --*left;
    return true;
  };
}

}  // namespace gaitlab::test
