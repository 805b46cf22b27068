#pragma once
// Rollout video (MJPG .avi, 10 fps): the camera image enlarged, predicted keypoints as red
// x-marks, corrected / tracked keypoints as green x-marks. Written to a temp file and renamed.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace dpga::eval {

class OverlayVideo {
 public:
  OverlayVideo(const std::string& path, int width, int height, int scale);
  ~OverlayVideo();
  // rgb: H x W x 3; predicted [K*2] of camera 0 (may be empty), override [K*2] + on [K].
  void add(const std::vector<uint8_t>& rgb, const std::vector<double>& predicted_px,
           const std::vector<double>& override_px, const std::vector<uint8_t>& override_on, int keypoints);
  void finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Draws the overlay into a BGR image of (W*scale) x (H*scale) bytes (shared with the UI).
std::vector<uint8_t> overlay_bgr(const std::vector<uint8_t>& rgb, int width, int height, int scale,
                                 const std::vector<double>& predicted_px, const std::vector<double>& override_px,
                                 const std::vector<uint8_t>& override_on, int keypoints);

}  // namespace dpga::eval
