#include "data/image_io.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "util/atomic_file.h"
#include "util/error.h"

namespace dpga::data {

void save_png(const std::string& path, const uint8_t* rgb, int width, int height) {
  require(width > 0 && height > 0 && rgb != nullptr, "cannot write '" + path + "': empty image");
  check_writable_destination(path);
  cv::Mat m(height, width, CV_8UC3, const_cast<uint8_t*>(rgb));
  cv::Mat bgr;
  cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  std::vector<uint8_t> png;
  require(cv::imencode(".png", bgr, png), "cannot encode '" + path + "' as PNG");
  write_file_atomically(path, png);
}

void save_png(const std::string& path, const std::vector<uint8_t>& rgb, int width, int height) {
  require(rgb.size() == static_cast<size_t>(width) * height * 3,
          "cannot write '" + path + "': " + std::to_string(rgb.size()) + " bytes is not " + std::to_string(width) +
              "x" + std::to_string(height) + "x3");
  save_png(path, rgb.data(), width, height);
}

std::vector<uint8_t> load_image_rgb(const std::string& path, int& width, int& height) {
  std::vector<uint8_t> bytes = read_file_bytes(path);
  cv::Mat bgr = cv::imdecode(bytes, cv::IMREAD_COLOR);
  require(!bgr.empty(), "cannot decode image '" + path + "'");
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  width = rgb.cols;
  height = rgb.rows;
  return std::vector<uint8_t>(rgb.data, rgb.data + rgb.total() * 3);
}

}  // namespace dpga::data
