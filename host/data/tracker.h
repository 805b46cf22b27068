#pragma once
// Keypoint labelling tracker (host side, OpenCV float): propagates first-frame clicks through an
// episode. Static keypoints stay at their click; dynamic ones are tracked frame to frame with
// OpenCV's pyramidal Lucas-Kanade (calcOpticalFlowPyrLK) and a forward-backward check. While a
// keypoint is lost, its frame-0 template is searched for near the last tracked position and the
// track resumes only when the match is verified (re-acquisition). docs/tracker.md.
//
// The header is free of OpenCV types so that callers stay light to compile.
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "data/episode.h"

namespace dpga::data {

// Defaults tuned on recorded 128x96 demonstrations (docs/tracker.md has the sweep).
struct TrackerParams {
  int window = 11;             // LK integration window side [px], odd, at every pyramid level
  int levels = 2;              // pyramid levels above full resolution (0 = no pyramid)
  int max_iterations = 30;     // per level
  double epsilon = 0.01;       // [px] stop when the update is smaller
  double fb_threshold = 1.0;   // [px] forward-backward error above which the point is lost
  double min_eig = 1e-4;       // OpenCV minEigThreshold (normalised by the window area)
  double border = 0.0;         // [px] a point closer than this to the image edge is lost
  bool color = true;           // track on RGB (3 channels); grey loses the red ring on the green table
  // Drift correction: after each frame-to-frame step, LK from the frame-0 template (click
  // position in frame 0) to the new frame, started at the frame-to-frame estimate; its result
  // replaces the estimate when it passes its own forward-backward check and moves it by at
  // most this much [px]. 0 = off (pure frame-to-frame tracking).
  double anchor_jump = 0.0;
  // Occlusion check: normalised cross-correlation between the window around the click in
  // frame 0 and the window around the tracked position; below this the keypoint is lost
  // (something else now covers it, e.g. the gripper). 0 = off.
  double min_template_ncc = 0.5;
  // Appearance continuity check: NCC between the window around the previous position in the
  // previous frame and the window around the new position; below this the step is lost (LK
  // jumped onto something that looks different). 0 = off.
  double min_step_ncc = 0.0;
  // Drift check: the frame-0 template (reacquire_window side) is searched by NCC within
  // drift_radius px of each new position; when it matches best more than max_drift px away,
  // the track has slid off the keypoint (particles piling onto the scoop tip) and the keypoint
  // is lost from this frame (re-acquisition may then find it again). 0 = off.
  double drift_radius = 4.0;
  double max_drift = 2.0;  // [px]
  // Re-acquisition while lost: the frame-0 template (reacquire_window side, around the click)
  // is searched by NCC within reacquire_radius px of the last tracked position. The best match
  // is accepted only when its NCC is >= reacquire_ncc, it beats every match farther than half
  // a template from it by reacquire_margin (no look-alike nearby, e.g. the next ring stripe),
  // LK from the frame-0 click started there (window `window`) moves it by at most
  // reacquire_max_shift px, passes the forward-backward check, and the LK window's NCC to the
  // frame-0 window is >= reacquire_ncc too. 0 = off (a lost keypoint stays lost).
  double reacquire_ncc = 0.8;
  int reacquire_window = 15;           // [px] search template side, odd, >= window
  double reacquire_radius = 24.0;      // [px] search radius around the last tracked position
  double reacquire_margin = 0.1;       // NCC margin of the best match over the best look-alike
  double reacquire_max_shift = 1.0;    // [px] NCC peak vs its LK refinement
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
// ones are kTracked while LK holds them, kLost from a failed check on (their position then stays
// at the last tracked one) and, once re-acquired, kReacquired until the next loss. Skipped
// keypoints are kMissing with position 0 in every frame.
// Creates camera_keypoints (with projected truth) when the episode has none.
void annotate_camera(Episode& ep, int cam, const FirstFrameClicks& clicks, const TrackerParams& params);

// Validates TrackerParams (throws dpga::Error on nonsense such as an even or tiny window).
void validate_tracker_params(const TrackerParams& params);

}  // namespace dpga::data
