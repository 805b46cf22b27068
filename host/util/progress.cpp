#include "util/progress.h"

#include <unistd.h>

#include <cstdio>

namespace dpga {

Progress::Progress(std::string label, int64_t total, bool enabled)
    : label_(std::move(label)), total_(total), enabled_(enabled), tty_(::isatty(2) != 0) {
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

Progress::~Progress() {
  if (enabled_ && !finished_ && done_ > 0) finish();
}

double Progress::rate() const {
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  return s > 0 ? done_ / s : 0.0;
}

void Progress::update(int64_t done, const std::string& msg) {
  done_ = done;
  msg_ = msg;
  if (!enabled_) return;
  auto now = std::chrono::steady_clock::now();
  double since = std::chrono::duration<double>(now - last_draw_).count();
  if (since < (tty_ ? 0.1 : 5.0) && done_ < total_) return;
  last_draw_ = now;
  draw(false);
}

void Progress::finish(const std::string& msg) {
  if (!msg.empty()) msg_ = msg;
  finished_ = true;
  if (enabled_) draw(true);
}

static std::string fmt_time(double s) {
  if (s < 0 || s > 1e7) return "?";
  int t = static_cast<int>(s + 0.5);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%d:%02d:%02d", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%d:%02d", t / 60, t % 60);
  return buf;
}

void Progress::draw(bool final) {
  const int width = 24;
  double frac = total_ > 0 ? static_cast<double>(done_) / total_ : 1.0;
  if (frac > 1) frac = 1;
  int fill = static_cast<int>(frac * width);
  std::string bar(fill, '#');
  bar += std::string(width - fill, '.');
  double r = rate();
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  double eta = r > 0 ? (total_ - done_) / r : -1;
  char line[512];
  std::snprintf(line, sizeof line, "%s [%s] %lld/%lld %.2f it/s %s %s %s", label_.c_str(), bar.c_str(),
                static_cast<long long>(done_), static_cast<long long>(total_), r,
                final ? "took" : "ETA", fmt_time(final ? elapsed : eta).c_str(), msg_.c_str());
  if (tty_)
    std::fprintf(stderr, "\r\033[K%s%s", line, final ? "\n" : "");
  else
    std::fprintf(stderr, "%s\n", line);
  std::fflush(stderr);
}

}  // namespace dpga
