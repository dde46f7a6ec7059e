// ParallelRanges: a loop over independent iterations split between the cores.
#pragma once

#include <algorithm>
#include <cstdlib>
#include <thread>
#include <vector>

namespace mimic {

// The most threads ParallelRanges starts (the calling thread included): the machine's cores
// (at most 8), or MIMIC_THREADS when it is set to a positive number (1: everything serial, for
// comparisons). Read once.
inline int MaxThreads() {
  static const int threads = [] {
    const char* env = std::getenv("MIMIC_THREADS");
    const int asked = env != nullptr ? std::atoi(env) : 0;
    return asked > 0 ? std::min(asked, 8) : static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 8u));
  }();
  return threads;
}

// Calls body(begin, end) on contiguous ranges covering [0, n) exactly once, one range per thread,
// the calling thread taking the first; returns when all are done. For loops whose iterations
// are independent and write disjoint outputs (each range keeps its own scratch): the result is
// the serial loop's, whatever the number of threads. Fewer than 2 * min_per_thread iterations
// run inline (a thread costs tens of microseconds to start).
template <class Body>
void ParallelRanges(int n, int min_per_thread, const Body& body) {
  const int threads = std::clamp(n / std::max(min_per_thread, 1), 1, MaxThreads());
  if (threads <= 1) {
    if (n > 0) body(0, n);
    return;
  }
  std::vector<std::thread> workers;
  workers.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) {
    workers.emplace_back([&body, n, threads, t] {
      body(static_cast<int>(static_cast<long long>(n) * t / threads),
           static_cast<int>(static_cast<long long>(n) * (t + 1) / threads));
    });
  }
  body(0, static_cast<int>(static_cast<long long>(n) / threads));
  for (std::thread& w : workers) w.join();
}

}  // namespace mimic
