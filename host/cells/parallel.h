#pragma once
// fn(i, worker) for i in [0, n) on `threads` std::threads (0 = hardware concurrency), items
// handed out in chunks by a shared counter; the first exception is rethrown after all joined.
// Written here because the host has no task library and this is all the stages need.
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace er {

inline int WorkerCount(int threads) {
  return threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

template <typename Fn>
void ParallelFor(std::size_t n, int threads, std::size_t grain, Fn&& fn) {
  const int workers = static_cast<int>(std::min<std::size_t>(WorkerCount(threads), std::max<std::size_t>(1, (n + grain - 1) / std::max<std::size_t>(grain, 1))));
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex mu;
  auto work = [&](int w) {
    for (;;) {
      const std::size_t a = next.fetch_add(grain);
      if (a >= n) return;
      const std::size_t b = std::min(n, a + grain);
      try {
        for (std::size_t i = a; i < b; ++i) fn(i, w);
      } catch (...) {
        std::lock_guard lock(mu);
        if (!failure) failure = std::current_exception();
        next = n;
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work, w);
  work(0);
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace er
