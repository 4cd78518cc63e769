// A parallel loop over [0, count) on a fixed number of threads. Work items are taken in index
// order from a shared counter; results must be written by index so the outcome does not depend
// on the thread count.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <thread>
#include <vector>

namespace mergemu::common {

// Runs body(i) for every i in [0, count); `done(completed)` is called from the calling thread
// roughly every 100 ms while the loop runs (for progress bars), and once at the end.
inline void ParallelFor(std::size_t count, unsigned threads,
                        const std::function<void(std::size_t)>& body,
                        const std::function<void(std::size_t)>& done = {}) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> completed{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < count; i = next++) {
      body(i);
      ++completed;
    }
  };
  std::vector<std::jthread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
  if (done) {
    // The calling thread reports progress instead of working when asked to, so reports arrive
    // on a steady clock.
    std::jthread own(worker);
    while (completed.load() < count) {
      done(completed.load());
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    done(count);
  } else {
    worker();
  }
}

}  // namespace mergemu::common
