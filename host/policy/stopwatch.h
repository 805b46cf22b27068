#pragma once
// Wall-clock stopwatch for the per-stage training timers (model.h StageTimes).
#include <chrono>

namespace dpga::policy {

class Stopwatch {
 public:
  Stopwatch() : t0_(std::chrono::steady_clock::now()) {}
  // Seconds since construction.
  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

 private:
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace dpga::policy
