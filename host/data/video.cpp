#include "data/video.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "util/atomic_file.h"
#include "util/error.h"

namespace dpga::data {
namespace fs = std::filesystem;

namespace {
constexpr int kScale = 4;       // nearest-neighbour upscale for viewing
constexpr int kShift = 4;       // sub-pixel drawing: coordinates in 1/16 px

// Upscaled, sub-pixel point of image coordinates (u, v) (pixel centres at integers).
cv::Point scaled(double u, double v) {
  const double f = 1 << kShift;
  return cv::Point(static_cast<int>(std::lround(((u + 0.5) * kScale - 0.5) * f)),
                   static_cast<int>(std::lround(((v + 0.5) * kScale - 0.5) * f)));
}

void draw_x(cv::Mat& img, cv::Point c, int half, const cv::Scalar& color) {
  const int h = half << kShift;
  cv::line(img, c + cv::Point(-h, -h), c + cv::Point(h, h), color, 2, cv::LINE_AA, kShift);
  cv::line(img, c + cv::Point(-h, h), c + cv::Point(h, -h), color, 2, cv::LINE_AA, kShift);
}
}  // namespace

void write_episode_video(const Episode& ep, int cam, const std::string& path, int fps) {
  require(cam >= 0 && cam < static_cast<int>(ep.cameras.size()),
          "video: camera index " + std::to_string(cam) + " out of range (episode has " +
              std::to_string(ep.cameras.size()) + " cameras)");
  require(ep.num_steps() > 0 && !ep.rgb[cam].empty(), "video: the episode has no frames");
  require(fps >= 1 && fps <= 240, "video: fps must be in 1..240");
  const fs::path dest(path);
  const std::string ext = dest.extension().string();
  int fourcc = 0, api = cv::CAP_ANY;
  if (ext == ".avi") {
    fourcc = cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
    api = cv::CAP_OPENCV_MJPEG;  // built into OpenCV: always available
  } else if (ext == ".mp4") {
    fourcc = cv::VideoWriter::fourcc('m', 'p', '4', 'v');
    api = cv::CAP_FFMPEG;
  } else {
    throw Error("video: '" + path + "' must end in .avi (MJPG) or .mp4 (MPEG-4 via FFmpeg)");
  }
  check_writable_destination(path);
  // The temporary file keeps the extension: the container is chosen by it.
  fs::path tmp = dest;
  tmp.replace_filename(dest.stem().string() + ".tmp." + std::to_string(::getpid()) + ext);

  const sim::Camera& c = ep.cameras[cam];
  const cv::Size size(c.width * kScale, c.height * kScale);
  const int K = ep.num_keypoints();
  const CameraKeypoints* ck = ep.camera_keypoints.size() > static_cast<size_t>(cam) ? &ep.camera_keypoints[cam] : nullptr;
  try {
    cv::VideoWriter writer;
    if (!writer.open(tmp.string(), api, fourcc, fps, size, true))
      throw Error("video: cannot open a writer for '" + path + "' (" + (ext == ".mp4" ? "FFmpeg backend" : "MJPG") +
                  " unavailable?)");
    cv::Mat bgr, big;
    for (int t = 0; t < ep.num_steps(); ++t) {
      cv::Mat rgb(c.height, c.width, CV_8UC3, const_cast<uint8_t*>(ep.frame(cam, t)));
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      cv::resize(bgr, big, size, 0, 0, cv::INTER_NEAREST);
      for (int k = 0; k < K && ck; ++k) {
        const bool dyn = ep.keypoints[k].dynamic;
        if (ck->truth.rows() == ep.num_steps()) {
          const double u = ck->truth(t, 2 * k), v = ck->truth(t, 2 * k + 1);
          if (std::isfinite(u) && std::isfinite(v))
            cv::circle(big, scaled(u, v), 6 << kShift, dyn ? cv::Scalar(0, 255, 255) : cv::Scalar(255, 255, 0), 1,
                       cv::LINE_AA, kShift);
        }
        if (ck->has_annotation()) {
          const auto st = static_cast<KeypointStatus>(ck->status[static_cast<size_t>(t) * K + k]);
          if (st == KeypointStatus::kMissing) continue;
          const cv::Scalar col = st == KeypointStatus::kLost ? cv::Scalar(150, 150, 150)
                                 : dyn                      ? cv::Scalar(255, 0, 255)
                                                            : cv::Scalar(0, 0, 255);
          draw_x(big, scaled(ck->annotated(t, 2 * k), ck->annotated(t, 2 * k + 1)), 4, col);
        }
      }
      char label[96];
      std::snprintf(label, sizeof label, "%s %s t=%d", ep.task.c_str(), c.name.c_str(), t);
      cv::putText(big, label, cv::Point(4, 14), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
      writer.write(big);
    }
    writer.release();
    std::error_code ec;
    require(fs::exists(tmp, ec) && fs::file_size(tmp, ec) > 0, "video: writing '" + path + "' failed");
    fs::rename(tmp, dest);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

}  // namespace dpga::data
