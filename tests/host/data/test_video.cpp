// Episode videos (MJPG .avi always; .mp4 when OpenCV's FFmpeg backend can write it) and the
// atomic PNG helper.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include <opencv2/videoio.hpp>

#include "data/image_io.h"
#include "data/tracker.h"
#include "data/video.h"
#include "synthetic_episode.h"
#include "util/error.h"

namespace fs = std::filesystem;
using namespace dpga::data;

namespace {
fs::path scratch(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("dpga_data_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

Episode annotated(int steps) {
  synth::SyntheticOptions o;
  o.steps = steps;
  // Leaves the image so that the video shows lost (grey) marks too.
  o.path = [](int t) { return Eigen::Vector2d(100.3 + 2.5 * t, 50.2); };
  Episode ep = synth::make_synthetic_episode(o);
  const RowMatrixXd& tr = ep.camera_keypoints[0].truth;
  annotate_camera(ep, 0, {Eigen::Vector2d(tr(0, 0), tr(0, 1)), Eigen::Vector2d(tr(0, 2), tr(0, 3))}, TrackerParams{});
  return ep;
}

// Frames, size and mean colour of a video read back with OpenCV.
int count_frames(const std::string& path, cv::Size& size, cv::Mat& first) {
  cv::VideoCapture cap(path);
  if (!cap.isOpened()) return -1;
  int n = 0;
  cv::Mat f;
  while (cap.read(f)) {
    if (n == 0) {
      size = f.size();
      first = f.clone();
    }
    ++n;
  }
  return n;
}
}  // namespace

TEST(Video, MjpgAviWithKeypointsDrawn) {
  fs::path d = scratch("video");
  Episode ep = annotated(16);
  const std::string path = (d / "ep.avi").string();
  write_episode_video(ep, 0, path);
  ASSERT_TRUE(fs::exists(path));
  for (const fs::directory_entry& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
  cv::Size size;
  cv::Mat first;
  EXPECT_EQ(count_frames(path, size, first), 16);
  EXPECT_EQ(size, cv::Size(128 * 4, 96 * 4));
  // The dynamic truth circle is drawn in yellow (BGR 0,255,255) around the blob centre, 6 px
  // upscaled radius: some pixel on it must be strongly yellow even after JPEG.
  const cv::Point c(static_cast<int>((100.3 + 0.5) * 4 - 0.5), static_cast<int>((50.2 + 0.5) * 4 - 0.5));
  bool yellow = false;
  for (int a = 0; a < 360 && !yellow; a += 5) {
    cv::Point p = c + cv::Point(static_cast<int>(6 * std::cos(a * M_PI / 180)), static_cast<int>(6 * std::sin(a * M_PI / 180)));
    cv::Vec3b px = first.at<cv::Vec3b>(p);
    yellow = px[0] < 110 && px[1] > 180 && px[2] > 180;
  }
  EXPECT_TRUE(yellow) << "no truth circle found around the dynamic keypoint";
  fs::remove_all(d);
}

TEST(Video, Mp4ThroughFfmpegWhenAvailable) {
  fs::path d = scratch("mp4");
  Episode ep = annotated(8);
  const std::string path = (d / "ep.mp4").string();
  try {
    write_episode_video(ep, 0, path);
  } catch (const dpga::Error& e) {
    if (std::getenv("CI")) FAIL() << e.what();
    GTEST_SKIP() << "mp4 not writable here: " << e.what();
  }
  cv::Size size;
  cv::Mat first;
  EXPECT_EQ(count_frames(path, size, first), 8);
  EXPECT_EQ(size, cv::Size(512, 384));
  fs::remove_all(d);
}

TEST(Video, BadInput) {
  fs::path d = scratch("video_bad");
  Episode ep = annotated(3);
  EXPECT_THROW(write_episode_video(ep, 0, (d / "ep.mkv").string()), dpga::Error);
  EXPECT_THROW(write_episode_video(ep, 1, (d / "ep.avi").string()), dpga::Error);
  EXPECT_THROW(write_episode_video(ep, 0, (d / "nodir" / "ep.avi").string()), dpga::Error);
  EXPECT_THROW(write_episode_video(ep, 0, (d / "ep.avi").string(), 0), dpga::Error);
  EXPECT_FALSE(fs::exists(d / "ep.avi"));
  fs::remove_all(d);
}

TEST(ImageIo, PngRoundTripBitExactAndAtomic) {
  fs::path d = scratch("png");
  const int w = 37, h = 23;
  std::vector<uint8_t> rgb(static_cast<size_t>(w) * h * 3);
  for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<uint8_t>(i * 7 + (i / 3) % 5);
  const std::string path = (d / "x.png").string();
  save_png(path, rgb, w, h);
  int rw = 0, rh = 0;
  std::vector<uint8_t> back = load_image_rgb(path, rw, rh);
  EXPECT_EQ(rw, w);
  EXPECT_EQ(rh, h);
  EXPECT_EQ(back, rgb);
  for (const fs::directory_entry& e : fs::directory_iterator(d)) EXPECT_EQ(e.path().filename(), "x.png");
  EXPECT_THROW(save_png(path, rgb, w + 1, h), dpga::Error);
  EXPECT_THROW(save_png((d / "nodir" / "y.png").string(), rgb, w, h), dpga::Error);
  EXPECT_THROW(load_image_rgb((d / "missing.png").string(), rw, rh), dpga::Error);
  fs::remove_all(d);
}
