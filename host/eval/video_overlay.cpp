#include "eval/video_overlay.h"

#include <cstdio>
#include <filesystem>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "util/error.h"

namespace dpga::eval {

namespace {
void xmark(cv::Mat& img, double u, double v, int scale, const cv::Scalar& colour) {
  const cv::Point c(static_cast<int>((u + 0.5) * scale), static_cast<int>((v + 0.5) * scale));
  const int r = 2 * scale;
  cv::line(img, c + cv::Point(-r, -r), c + cv::Point(r, r), colour, 2);
  cv::line(img, c + cv::Point(-r, r), c + cv::Point(r, -r), colour, 2);
}
}  // namespace

std::vector<uint8_t> overlay_bgr(const std::vector<uint8_t>& rgb, int W, int H, int scale,
                                 const std::vector<double>& pred, const std::vector<double>& ovr,
                                 const std::vector<uint8_t>& on, int K) {
  cv::Mat src(H, W, CV_8UC3, const_cast<uint8_t*>(rgb.data())), bgr, big;
  cv::cvtColor(src, bgr, cv::COLOR_RGB2BGR);
  cv::resize(bgr, big, cv::Size(W * scale, H * scale), 0, 0, cv::INTER_NEAREST);
  for (int k = 0; k < K; ++k) {
    if (pred.size() >= static_cast<size_t>(2 * K)) xmark(big, pred[2 * k], pred[2 * k + 1], scale, {0, 0, 255});
    if (on.size() >= static_cast<size_t>(K) && on[k]) xmark(big, ovr[2 * k], ovr[2 * k + 1], scale, {0, 255, 0});
  }
  return std::vector<uint8_t>(big.data, big.data + big.total() * 3);
}

struct OverlayVideo::Impl {
  std::string path, tmp;
  int w, h, scale;
  cv::VideoWriter writer;
  std::vector<double> last_pred, last_ovr;
  std::vector<uint8_t> last_on;
};

OverlayVideo::OverlayVideo(const std::string& path, int w, int h, int scale) : impl_(new Impl) {
  impl_->path = path;
  impl_->tmp = path + ".part.avi";
  impl_->w = w;
  impl_->h = h;
  impl_->scale = scale;
  impl_->writer.open(impl_->tmp, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, cv::Size(w * scale, h * scale));
  require(impl_->writer.isOpened(), "cannot write video " + path);
}

OverlayVideo::~OverlayVideo() {
  if (impl_ && impl_->writer.isOpened()) {
    impl_->writer.release();
    std::remove(impl_->tmp.c_str());
  }
}

void OverlayVideo::add(const std::vector<uint8_t>& rgb, const std::vector<double>& pred,
                       const std::vector<double>& ovr, const std::vector<uint8_t>& on, int K) {
  // Frames between policy calls repeat the last marks (the policy's keypoints of its last call).
  if (!pred.empty() || !on.empty()) {
    impl_->last_pred = pred;
    impl_->last_ovr = ovr;
    impl_->last_on = on;
  }
  std::vector<uint8_t> b =
      overlay_bgr(rgb, impl_->w, impl_->h, impl_->scale, impl_->last_pred, impl_->last_ovr, impl_->last_on, K);
  cv::Mat m(impl_->h * impl_->scale, impl_->w * impl_->scale, CV_8UC3, b.data());
  impl_->writer.write(m);
}

void OverlayVideo::finish() {
  impl_->writer.release();
  std::filesystem::rename(impl_->tmp, impl_->path);
}

}  // namespace dpga::eval
