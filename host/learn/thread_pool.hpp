#pragma once
// A fixed set of worker threads that maps a function over indices 0..n-1, batch after batch. Each
// result lands in its own slot, so the output order never depends on scheduling; results equal
// serial evaluation as long as `f` derives any randomness from its index (its own seeded stream),
// never from a shared generator. The workers live as long as the pool: a training run keeps one,
// so per-thread state (ODE's per-thread data above all) is set up once per run, not once per
// generation, and never piles up for threads that have gone.
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace gaitlab::host {

class WorkerPool {
 public:
  // threads <= 1: no workers; every map runs inline on the caller's thread.
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return workers_.empty() ? 1 : static_cast<int>(workers_.size()); }

  // f(i) for every i, results in index order. The first exception thrown by any item is rethrown
  // here after every item of the batch has finished.
  template <typename F>
  auto map(size_t n, F&& f) -> std::vector<std::invoke_result_t<F&, size_t>> {
    using Result = std::invoke_result_t<F&, size_t>;
    // vector<bool> packs bits: two threads writing neighbouring slots would race.
    static_assert(!std::is_same_v<Result, bool>, "WorkerPool::map: return char or int, not bool");
    std::vector<Result> results(n);
    if (workers_.empty() || n <= 1) {
      for (size_t i = 0; i < n; ++i) results[i] = f(i);
      return results;
    }
    run_batch(n, [&](size_t i) { results[i] = f(i); });
    return results;
  }

 private:
  void run_batch(size_t n, const std::function<void(size_t)>& item);
  void work();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const std::function<void(size_t)>* item_ = nullptr;  // the batch being run, null between batches
  size_t size_ = 0;
  size_t next_ = 0;        // next index to hand out
  size_t unfinished_ = 0;  // items handed out or waiting, not yet done
  uint64_t batch_ = 0;     // bumped per batch, so a worker never runs one twice
  bool quit_ = false;
  std::exception_ptr error_;
};

// One-off map on a pool of its own (tests, single batches); loops keep a WorkerPool.
template <typename F>
auto parallel_map(size_t n, int threads, F&& f) -> std::vector<std::invoke_result_t<F&, size_t>> {
  WorkerPool pool(threads);
  return pool.map(n, std::forward<F>(f));
}

}  // namespace gaitlab::host
