// The suite's one parallel loop (docs/architecture.md "Determinism" says why it is not
// cv::parallel_for_): f(i) for i in [0, n) on `threads` threads. Work is taken in order from an
// atomic counter; callers make results independent of which thread ran what (per-item seeds,
// one output slot per item), so output bytes never depend on scheduling. The first exception is
// rethrown.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace stereocal {

// `requested` threads, or every core when it is 0 or less.
inline int ThreadCount(int requested) {
  return requested > 0 ? requested
                       : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// OpenCV's own parallel loops (inside SIFT, SGBM, ...) run on one thread while this scope lives
// when `serial`, so that they do not compete with a ParallelFor whose items call OpenCV; the
// previous count comes back also when an item throws. OpenCV's count is process-global, which is
// why nothing else in the suite sets it.
class OpenCvSerialScope {
 public:
  explicit OpenCvSerialScope(bool serial);
  ~OpenCvSerialScope();
  OpenCvSerialScope(const OpenCvSerialScope&) = delete;
  OpenCvSerialScope& operator=(const OpenCvSerialScope&) = delete;

 private:
  int saved_;
};

template <typename F>
void ParallelFor(int n, int threads, F&& f) {
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (;;) {
      const int i = next++;
      if (i >= n) return;
      try {
        f(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = n;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min(std::max(1, threads), std::max(1, n)); ++t)
    pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

// ParallelFor over items that call OpenCV, OpenCV's own loops serial inside them.
template <typename F>
void ParallelForOpenCv(int n, int threads, F&& f) {
  const OpenCvSerialScope serial(true);
  ParallelFor(n, threads, std::forward<F>(f));
}

}  // namespace stereocal
