#pragma once
// Parallel map over indices 0..n-1 on Boost.Asio's thread_pool. Each result lands in its own slot, so
// the output order never depends on scheduling; results equal serial evaluation as long as `f`
// derives any randomness from its index (its own seeded stream), never from a shared generator.
#include <boost/asio/post.hpp>
#include <boost/asio/thread_pool.hpp>

#include <cstddef>
#include <exception>
#include <mutex>
#include <type_traits>
#include <vector>

namespace gaitlab::host {

// threads <= 1 runs inline on the caller's thread. The first exception thrown by any item is
// rethrown here after every item has finished.
template <typename F>
auto parallel_map(size_t n, int threads, F&& f) -> std::vector<std::invoke_result_t<F&, size_t>> {
  using Result = std::invoke_result_t<F&, size_t>;
  // vector<bool> packs bits: two threads writing neighbouring slots would race.
  static_assert(!std::is_same_v<Result, bool>, "parallel_map: return char or int, not bool");
  std::vector<Result> results(n);
  if (threads <= 1 || n <= 1) {
    for (size_t i = 0; i < n; ++i) results[i] = f(i);
    return results;
  }
  std::exception_ptr error;
  std::mutex error_mutex;
  boost::asio::thread_pool pool(static_cast<size_t>(threads));
  for (size_t i = 0; i < n; ++i) {
    boost::asio::post(pool, [&, i] {
      try {
        results[i] = f(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    });
  }
  pool.join();
  if (error) std::rethrow_exception(error);
  return results;
}

}  // namespace gaitlab::host
