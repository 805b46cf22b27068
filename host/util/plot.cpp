#include "util/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "util/atomic_file.h"
#include "util/error.h"

namespace dpga::plot {
namespace {

// A distinguishable palette (BGR), matplotlib's tab10 order.
const cv::Scalar kColors[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44},  {40, 39, 214},  {189, 103, 148},
                              {75, 86, 140},  {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23}};
cv::Scalar color(size_t i) { return kColors[i % 10]; }

const int kFont = cv::FONT_HERSHEY_SIMPLEX;

void text(cv::Mat& img, const std::string& s, cv::Point p, double scale = 0.45, cv::Scalar c = {0, 0, 0}) {
  cv::putText(img, s, p, kFont, scale, c, 1, cv::LINE_AA);
}
int text_width(const std::string& s, double scale = 0.45) {
  int base = 0;
  return cv::getTextSize(s, kFont, scale, 1, &base).width;
}

std::string fmt(double v) {
  char buf[32];
  if (v != 0 && (std::fabs(v) >= 1e5 || std::fabs(v) < 1e-3))
    std::snprintf(buf, sizeof buf, "%.0e", v);
  else
    std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Ticks at 1/2/5 x 10^k covering [lo, hi] with about `n` intervals.
std::vector<double> nice_ticks(double lo, double hi, int n) {
  double span = hi - lo;
  if (!(span > 0)) span = std::fabs(lo) > 0 ? std::fabs(lo) : 1.0;
  double raw = span / n, mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  std::vector<double> t;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) t.push_back(std::fabs(v) < 1e-12 * step ? 0 : v);
  return t;
}

struct Frame {
  cv::Rect area;  // plotting area in pixels
  double x0, x1, y0, y1;
  bool log_y;
  double ty(double y) const { return log_y ? std::log10(y) : y; }
  cv::Point2d map(double x, double y) const {
    double u = (x - x0) / (x1 - x0), v = (ty(y) - y0) / (y1 - y0);
    return {area.x + u * area.width, area.y + (1 - v) * area.height};
  }
};

void draw_axes(cv::Mat& img, const Frame& f, const std::string& title, const std::string& xl, const std::string& yl,
               bool x_ticks) {
  cv::rectangle(img, f.area, {0, 0, 0}, 1);
  // y ticks (decades on a log axis)
  std::vector<double> yt;
  if (f.log_y) {
    for (double e = std::ceil(f.y0); e <= f.y1 + 1e-9; e += 1) yt.push_back(std::pow(10.0, e));
    if (yt.size() < 2) yt = {std::pow(10.0, f.y0), std::pow(10.0, f.y1)};
  } else {
    yt = nice_ticks(f.y0, f.y1, 6);
  }
  for (double v : yt) {
    cv::Point2d p = f.map(f.x0, v);
    if (p.y < f.area.y - 1 || p.y > f.area.y + f.area.height + 1) continue;
    cv::line(img, {f.area.x, int(p.y)}, {f.area.x + f.area.width, int(p.y)}, {225, 225, 225}, 1);
    std::string s = fmt(v);
    text(img, s, {f.area.x - 6 - text_width(s), int(p.y) + 4});
  }
  if (x_ticks)
    for (double v : nice_ticks(f.x0, f.x1, 8)) {
      cv::Point2d p = f.map(v, f.log_y ? std::pow(10.0, f.y0) : f.y0);
      std::string s = fmt(v);
      cv::line(img, {int(p.x), f.area.y + f.area.height}, {int(p.x), f.area.y + f.area.height + 4}, {0, 0, 0}, 1);
      text(img, s, {int(p.x) - text_width(s) / 2, f.area.y + f.area.height + 18});
    }
  text(img, title, {(img.cols - text_width(title, 0.6)) / 2, 22}, 0.6);
  if (!xl.empty()) text(img, xl, {f.area.x + (f.area.width - text_width(xl)) / 2, img.rows - 8});
  if (!yl.empty()) text(img, yl, {6, f.area.y - 8});
}

void draw_legend(cv::Mat& img, const Frame& f, const std::vector<std::string>& labels) {
  int w = 0;
  for (auto& l : labels) w = std::max(w, text_width(l));
  int x = f.area.x + f.area.width - w - 40, y = f.area.y + 8;
  cv::rectangle(img, cv::Rect(x - 6, y - 4, w + 40, 18 * int(labels.size()) + 6), {255, 255, 255}, cv::FILLED);
  cv::rectangle(img, cv::Rect(x - 6, y - 4, w + 40, 18 * int(labels.size()) + 6), {160, 160, 160}, 1);
  for (size_t i = 0; i < labels.size(); ++i) {
    int yy = y + 18 * int(i) + 9;
    cv::line(img, {x, yy}, {x + 22, yy}, color(i), 2, cv::LINE_AA);
    text(img, labels[i], {x + 28, yy + 4});
  }
}

std::vector<unsigned char> encode(const cv::Mat& img) {
  std::vector<unsigned char> png;
  require(cv::imencode(".png", img, png), "plot: PNG encoding failed");
  return png;
}

}  // namespace

std::vector<double> moving_average(const std::vector<double>& y, int window) {
  std::vector<double> out(y.size());
  double sum = 0;
  int n = 0;
  for (size_t i = 0; i < y.size(); ++i) {
    sum += y[i];
    ++n;
    if (n > window) {
      sum -= y[i - window];
      --n;
    }
    out[i] = sum / n;
  }
  return out;
}

std::vector<unsigned char> render_png(const LineChart& c) {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  auto usable = [&](double x, double y) { return std::isfinite(x) && std::isfinite(y) && (!c.log_y || y > 0); };
  for (const Series& s : c.series) {
    require(s.x.size() == s.y.size(), "plot: series '" + s.label + "' has x and y of different lengths");
    for (size_t i = 0; i < s.x.size(); ++i)
      if (usable(s.x[i], s.y[i])) {
        double y = c.log_y ? std::log10(s.y[i]) : s.y[i];
        x0 = std::min(x0, s.x[i]), x1 = std::max(x1, s.x[i]);
        y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
  }
  require(std::isfinite(x0), "plot: '" + c.title + "' has no drawable point");
  if (x1 == x0) x1 = x0 + 1;
  if (y1 == y0) y0 -= 0.5, y1 += 0.5;
  const double pad = 0.04 * (y1 - y0);
  y0 -= pad, y1 += pad;
  cv::Mat img(c.height, c.width, CV_8UC3, cv::Scalar(255, 255, 255));
  Frame f{cv::Rect(70, 40, c.width - 90, c.height - 80), x0, x1, y0, y1, c.log_y};
  draw_axes(img, f, c.title, c.x_label, c.y_label, true);
  std::vector<std::string> labels;
  for (size_t k = 0; k < c.series.size(); ++k) {
    const Series& s = c.series[k];
    labels.push_back(s.label);
    bool have = false;
    cv::Point2d prev;
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!usable(s.x[i], s.y[i])) {
        have = false;
        continue;
      }
      cv::Point2d p = f.map(s.x[i], s.y[i]);
      if (have) cv::line(img, prev, p, color(k), 1, cv::LINE_AA);
      else if (i + 1 == s.x.size() || !usable(s.x[i + 1], s.y[i + 1])) cv::circle(img, p, 2, color(k), cv::FILLED);
      prev = p;
      have = true;
    }
  }
  draw_legend(img, f, labels);
  return encode(img);
}

std::vector<unsigned char> render_png(const BarChart& c) {
  require(!c.categories.empty() && !c.values.empty(), "plot: bar chart '" + c.title + "' is empty");
  double ymax = c.y_max;
  for (const auto& s : c.values) {
    require(s.size() == c.categories.size(), "plot: bar chart '" + c.title + "' has a series of the wrong length");
    if (c.y_max <= 0)
      for (double v : s)
        if (std::isfinite(v)) ymax = std::max(ymax, v);
  }
  if (!(ymax > 0)) ymax = 1;
  cv::Mat img(c.height, c.width, CV_8UC3, cv::Scalar(255, 255, 255));
  Frame f{cv::Rect(70, 40, c.width - 90, c.height - 100), 0, double(c.categories.size()), 0, ymax * 1.08, false};
  draw_axes(img, f, c.title, "", c.y_label, false);
  const size_t ns = c.values.size();
  const double group = double(f.area.width) / c.categories.size(), bar = 0.8 * group / ns;
  for (size_t g = 0; g < c.categories.size(); ++g) {
    for (size_t s = 0; s < ns; ++s) {
      double v = c.values[s][g];
      if (!std::isfinite(v)) continue;
      int xa = int(f.area.x + g * group + 0.1 * group + s * bar);
      cv::Point2d top = f.map(0, v);
      cv::rectangle(img, cv::Point(xa, int(top.y)), cv::Point(int(xa + bar) - 1, f.area.y + f.area.height), color(s),
                    cv::FILLED);
      std::string lab = fmt(v);
      text(img, lab, {xa + int(bar - text_width(lab, 0.35)) / 2, int(top.y) - 3}, 0.35);
    }
    const std::string& name = c.categories[g];
    text(img, name, {int(f.area.x + (g + 0.5) * group) - text_width(name) / 2, f.area.y + f.area.height + 18});
  }
  if (ns > 1 || !c.series_labels.empty()) draw_legend(img, f, c.series_labels);
  return encode(img);
}

void write_png(const std::string& path, const LineChart& chart) {
  auto png = render_png(chart);
  write_file_atomically(path, std::vector<uint8_t>(png.begin(), png.end()));
}
void write_png(const std::string& path, const BarChart& chart) {
  auto png = render_png(chart);
  write_file_atomically(path, std::vector<uint8_t>(png.begin(), png.end()));
}

}  // namespace dpga::plot
