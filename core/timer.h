// Wall-clock stopwatch for the timings every command reports (`timings_s` in calibration.json and
// summary.json). steady_clock, so a clock step during a night's run cannot give negative times.
#pragma once

#include <chrono>

namespace stereocal {

class Stopwatch {
 public:
  using Clock = std::chrono::steady_clock;
  Stopwatch() : start_(Clock::now()) {}
  // Seconds since construction or the last Restart().
  double Seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  // Seconds so far, and starts again: for consecutive phases timed with one watch.
  double Lap() {
    const Clock::time_point now = Clock::now();
    const double s = std::chrono::duration<double>(now - start_).count();
    start_ = now;
    return s;
  }
  void Restart() { start_ = Clock::now(); }

 private:
  Clock::time_point start_;
};

}  // namespace stereocal
