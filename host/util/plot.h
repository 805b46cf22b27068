#pragma once
// Small PNG charts drawn with OpenCV (training curves, evaluation bar charts). No plotting
// library: axes with "nice" ticks, optional log-scale y, a legend; written atomically.
#include <string>
#include <vector>

namespace dpga::plot {

struct Series {
  std::string label;
  std::vector<double> x, y;  // same length; non-finite points are skipped (gaps)
};

struct LineChart {
  std::string title, x_label, y_label;
  bool log_y = false;  // non-positive values are skipped on a log axis
  int width = 900, height = 500;
  std::vector<Series> series;
};

struct BarChart {
  std::string title, y_label;
  std::vector<std::string> categories;     // groups along x
  std::vector<std::string> series_labels;  // bars within a group
  std::vector<std::vector<double>> values; // [series][category]
  double y_max = 0;                        // 0 = from the data
  int width = 900, height = 500;
};

// Render to PNG bytes (throws dpga::Error when a chart has no drawable point).
std::vector<unsigned char> render_png(const LineChart& chart);
std::vector<unsigned char> render_png(const BarChart& chart);
// Render and write atomically.
void write_png(const std::string& path, const LineChart& chart);
void write_png(const std::string& path, const BarChart& chart);

// Trailing moving average over `window` points (for noisy per-step losses).
std::vector<double> moving_average(const std::vector<double>& y, int window);

}  // namespace dpga::plot
