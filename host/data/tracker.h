#pragma once
// Keypoint labelling tracker (host side, OpenCV float): propagates first-frame clicks through an
// episode. Static keypoints stay at their click; dynamic ones are tracked frame to frame with
// OpenCV's pyramidal Lucas-Kanade (calcOpticalFlowPyrLK) and a forward-backward check. After a
// loss a keypoint stays lost for the rest of the episode (no re-detection). docs/tracker.md.
//
// The header is free of OpenCV types so that callers stay light to compile.
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "data/episode.h"

namespace dpga::data {

// Defaults tuned for 128x96 frames (docs/tracker.md has the sweep).
struct TrackerParams {
  int window = 15;             // LK integration window side [px], odd, at every pyramid level
  int levels = 2;              // pyramid levels above full resolution (0 = no pyramid)
  int max_iterations = 30;     // per level
  double epsilon = 0.01;       // [px] stop when the update is smaller
  double fb_threshold = 1.0;   // [px] forward-backward error above which the point is lost
  double min_eig = 1e-4;       // OpenCV minEigThreshold (normalised by the window area)
  double border = 0.0;         // [px] a point closer than this to the image edge is lost
  bool color = false;          // track on the RGB image (3 channels) instead of grey
};

// One point tracked from a frame to the next.
struct TrackStep {
  Eigen::Vector2d pos = Eigen::Vector2d::Zero();  // position in the next frame [px]
  double fb_error = 0;                             // |backward(forward(p)) - p| [px]
  bool ok = false;                                 // LK converged, FB and border checks passed
};

// Tracks `points` (pixel coordinates, OpenCV/camera.h convention: pixel centres at integers)
// from RGB frame `prev` to RGB frame `next` (H x W x 3, row-major), with a forward-backward check.
std::vector<TrackStep> track_points(const uint8_t* prev, const uint8_t* next, int width, int height,
                                    const std::vector<Eigen::Vector2d>& points, const TrackerParams& params);

// First-frame clicks of one camera: one optional position per keypoint (nullopt = skipped).
using FirstFrameClicks = std::vector<std::optional<Eigen::Vector2d>>;

// Writes camera `cam`'s annotation channels (annotated T x 2K, status T*K) from the clicks:
// frame 0 = kClicked at the click; static keypoints are kStatic at the click for t >= 1; dynamic
// ones are kTracked while LK holds them and kLost from the first failure on (their position then
// stays at the last tracked one). Skipped keypoints are kMissing with position 0 in every frame.
// Creates camera_keypoints (with projected truth) when the episode has none.
void annotate_camera(Episode& ep, int cam, const FirstFrameClicks& clicks, const TrackerParams& params);

// Validates TrackerParams (throws dpga::Error on nonsense such as an even or tiny window).
void validate_tracker_params(const TrackerParams& params);

}  // namespace dpga::data
