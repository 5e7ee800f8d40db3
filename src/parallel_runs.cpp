#include "src/parallel_runs.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace nmpc {

void RunInParallel(size_t count, int jobs, const std::function<bool(size_t i)>& run,
                   const RunsProgressFn& progress) {
  const int total = static_cast<int>(count);
  int threads_wanted = jobs > 0 ? jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads_wanted = std::max(1, std::min(threads_wanted, total));
  std::atomic<size_t> next{0};
  std::mutex mutex;
  std::condition_variable changed;
  int done = 0, failed = 0;
  std::exception_ptr error;
  const auto worker = [&] {
    for (;;) {
      const size_t i = next.fetch_add(1);
      if (i >= count) return;
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (error) return;
      }
      try {
        const bool pass = run(i);
        std::lock_guard<std::mutex> lock(mutex);
        ++done;
        failed += pass ? 0 : 1;
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
      }
      changed.notify_one();
    }
  };
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  std::vector<std::thread> threads;
  for (int t = 0; t < threads_wanted; ++t) threads.emplace_back(worker);
  {
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      const bool finished = done == total || error;
      if (progress) {
        const int d = done, f = failed;
        lock.unlock();
        progress(d, f, total, elapsed());
        lock.lock();
      }
      if (finished) break;
      changed.wait_for(lock, std::chrono::milliseconds(500));
    }
  }
  for (std::thread& t : threads) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace nmpc
