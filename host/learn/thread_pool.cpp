#include "host/learn/thread_pool.hpp"

namespace gaitlab::host {

WorkerPool::WorkerPool(int threads) {
  if (threads <= 1) return;
  workers_.reserve(static_cast<size_t>(threads));
  for (int i = 0; i < threads; ++i) workers_.emplace_back([this] { work(); });
}

WorkerPool::~WorkerPool() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    quit_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void WorkerPool::run_batch(size_t n, const std::function<void(size_t)>& item) {
  std::unique_lock<std::mutex> lock(mutex_);
  item_ = &item;
  size_ = n;
  next_ = 0;
  unfinished_ = n;
  error_ = nullptr;
  ++batch_;
  wake_.notify_all();
  done_.wait(lock, [this] { return unfinished_ == 0; });
  item_ = nullptr;
  if (error_) {
    std::exception_ptr error = error_;
    error_ = nullptr;
    std::rethrow_exception(error);
  }
}

void WorkerPool::work() {
  uint64_t seen = 0;
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    wake_.wait(lock, [&] { return quit_ || (item_ != nullptr && batch_ != seen && next_ < size_); });
    if (quit_) return;
    seen = batch_;
    // Items are whole episodes or genome evaluations: one lock per item costs nothing beside them.
    while (item_ != nullptr && next_ < size_) {
      const size_t i = next_++;
      const std::function<void(size_t)>& item = *item_;
      lock.unlock();
      std::exception_ptr error;
      try {
        item(i);
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      if (error && !error_) error_ = error;
      if (--unfinished_ == 0) done_.notify_one();
    }
  }
}

}  // namespace gaitlab::host
