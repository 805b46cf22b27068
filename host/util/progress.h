#pragma once
// A one-line progress bar on stderr for long work: "label [#####.....] 42/100 3.1 it/s ETA 0:19 msg".
// Redraws at most ~10 times a second; when stderr is not a terminal it prints a plain line every
// few seconds instead, so CI logs and `| tee` stay readable.
#include <chrono>
#include <cstdint>
#include <string>

namespace dpga {

class Progress {
 public:
  Progress(std::string label, int64_t total, bool enabled = true);
  ~Progress();
  // Advances to `done` items, with an optional message (losses, success rate, ...).
  void update(int64_t done, const std::string& msg = "");
  // Draws the final state and a newline.
  void finish(const std::string& msg = "");
  double rate() const;  // items per second so far

 private:
  void draw(bool final);
  std::string label_, msg_;
  int64_t total_, done_ = 0;
  bool enabled_, tty_, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace dpga
