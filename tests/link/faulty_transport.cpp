#include "faulty_transport.hpp"

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <thread>
#include <vector>

namespace gaitlab::test {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

struct Chunk {
  Clock::time_point due;
  std::vector<uint8_t> bytes;
};

// Cuts a byte stream into wire frames, asks the rule about each and stamps the kept ones with the
// time they may leave. Due times never go backwards, so a shorter delay cannot reorder bytes.
class Splitter {
 public:
  void push(const uint8_t* data, size_t len, LinkFaults& faults, bool to_board,
            std::deque<Chunk>& out) {
    for (size_t i = 0; i < len; ++i) {
      partial_.push_back(data[i]);
      const bool framed = probe_.push(data[i]);
      if (data[i] != proto::kDelimiter) continue;
      std::lock_guard<std::mutex> lock(faults.mutex);
      const LinkFaults::Rule& rule = to_board ? faults.to_board : faults.to_host;
      if (framed && rule && rule(probe_.frame())) {
        ++(to_board ? faults.dropped_to_board : faults.dropped_to_host);
      } else {
        last_due_ = std::max(last_due_, Clock::now() + faults.delay);
        out.push_back({last_due_, partial_});
        if (framed && !to_board && faults.twice_to_host && faults.twice_to_host(probe_.frame()))
          out.push_back({last_due_, partial_});
      }
      partial_.clear();
    }
  }

 private:
  proto::FrameReceiver probe_;
  std::vector<uint8_t> partial_;
  Clock::time_point last_due_{};
};

class FaultyTransport final : public host::Transport {
 public:
  FaultyTransport(std::unique_ptr<host::Transport> inner, std::shared_ptr<LinkFaults> faults)
      : inner_(std::move(inner)), faults_(std::move(faults)), pump_([this] { pump(); }) {}
  ~FaultyTransport() override {
    {
      std::lock_guard<std::mutex> lock(tx_mutex_);
      stop_ = true;
    }
    tx_cv_.notify_all();
    pump_.join();
  }

  void write(const uint8_t* data, size_t len) override {
    std::lock_guard<std::mutex> lock(tx_mutex_);
    if (!tx_error_.empty()) throw host::LinkError(tx_error_);
    to_board_.push(data, len, *faults_, true, tx_queue_);
    tx_cv_.notify_all();
  }

  size_t read_some(uint8_t* buf, size_t cap, milliseconds timeout) override {
    const Clock::time_point deadline = Clock::now() + timeout;
    for (;;) {
      const Clock::time_point now = Clock::now();
      size_t n = 0;
      while (!rx_queue_.empty() && rx_queue_.front().due <= now && n < cap) {
        Chunk& c = rx_queue_.front();
        const size_t take = std::min(cap - n, c.bytes.size());
        std::copy_n(c.bytes.begin(), take, buf + n);
        c.bytes.erase(c.bytes.begin(), c.bytes.begin() + static_cast<std::ptrdiff_t>(take));
        n += take;
        if (c.bytes.empty()) rx_queue_.pop_front();
      }
      if (n != 0 || now >= deadline) return n;
      milliseconds slice = std::chrono::duration_cast<milliseconds>(deadline - now) + milliseconds(1);
      if (!rx_queue_.empty())
        slice = std::min(slice, std::chrono::duration_cast<milliseconds>(rx_queue_.front().due - now) +
                                    milliseconds(1));
      slice = std::min(slice, milliseconds(5));
      uint8_t tmp[256];
      const size_t got = inner_->read_some(tmp, sizeof tmp, slice);
      to_host_.push(tmp, got, *faults_, false, rx_queue_);
    }
  }

  std::string describe() const override { return inner_->describe(); }

 private:
  void pump() {
    std::unique_lock<std::mutex> lock(tx_mutex_);
    while (!stop_) {
      if (tx_queue_.empty()) {
        tx_cv_.wait(lock);
        continue;
      }
      if (Clock::now() < tx_queue_.front().due) {
        tx_cv_.wait_until(lock, tx_queue_.front().due);
        continue;
      }
      Chunk c = std::move(tx_queue_.front());
      tx_queue_.pop_front();
      try {
        inner_->write(c.bytes.data(), c.bytes.size());
      } catch (const host::LinkError& e) {
        tx_error_ = e.what();
      }
    }
  }

  std::unique_ptr<host::Transport> inner_;
  std::shared_ptr<LinkFaults> faults_;
  std::mutex tx_mutex_;
  std::condition_variable tx_cv_;
  std::deque<Chunk> tx_queue_;
  Splitter to_board_;
  std::string tx_error_;
  bool stop_ = false;
  std::deque<Chunk> rx_queue_;  // the session's reader thread only
  Splitter to_host_;
  std::thread pump_;
};

}  // namespace

std::unique_ptr<host::Transport> make_faulty_transport(std::unique_ptr<host::Transport> inner,
                                                       std::shared_ptr<LinkFaults> faults) {
  return std::make_unique<FaultyTransport>(std::move(inner), std::move(faults));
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
