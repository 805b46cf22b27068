#pragma once
// First-frame keypoint clicks: the oracle (projected truth + Gaussian click noise, as a
// person's click would be) and the interactive OpenCV window (`dpga annotate --interactive`).
// The clicks then go to annotate_camera() (data/tracker.h), which tracks them through the episode.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "data/episode.h"
#include "data/tracker.h"

namespace dpga::data {

struct OracleClickOptions {
  double noise_px = 0.0;  // sigma of the Gaussian click noise per coordinate [px]
  uint64_t seed = 0;
};

// Oracle clicks on frame 0 of camera `cam`: truth + N(0, noise_px^2) per coordinate, drawn from
// a generator seeded by (seed, episode_index, cam, keypoint), so a click does not depend on the
// order episodes are processed in. A keypoint whose truth is not inside the first frame cannot
// be clicked (nullopt); a noisy click falling outside the image is clamped to its edge.
FirstFrameClicks oracle_clicks(const Episode& ep, int cam, const OracleClickOptions& options);

// State of one interactive clicking session (one camera of one episode), separate from the
// window so that the key and click logic is testable without a display.
//   left click: place the current keypoint and move to the next one
//   u: undo (go back one keypoint and clear it)     s: skip the current keypoint
//   n / Enter: accept (keypoints not placed yet are skipped)     q / Esc: abort everything
class ClickSession {
 public:
  ClickSession(std::vector<KeypointInfo> keypoints, int width, int height);
  enum class State { kClicking, kAccepted, kAborted };

  // A click at image coordinates (u, v) [px, pixel centres at integers]; clamped to the image.
  void click(double u, double v);
  // A key code as returned by cv::waitKey (only the low byte is looked at).
  void key(int code);

  State state() const { return state_; }
  // Index of the keypoint the next click places (== number of keypoints when all are handled).
  int current() const { return current_; }
  const FirstFrameClicks& clicks() const { return clicks_; }
  const std::vector<KeypointInfo>& keypoints() const { return keypoints_; }
  // One line for the window's caption: what to click now.
  std::string prompt() const;

 private:
  std::vector<KeypointInfo> keypoints_;
  int width_, height_;
  FirstFrameClicks clicks_;
  int current_ = 0;
  State state_ = State::kClicking;
};

// Throws dpga::Error("... needs a display ($DISPLAY is not set)") when no X display is available.
void require_display();

// Shows frame 0 of camera `cam` enlarged `scale` times in an OpenCV window and runs a
// ClickSession. Returns the clicks, or nullopt when the user aborted with q / Esc.
std::optional<FirstFrameClicks> interactive_clicks(const Episode& ep, int cam, const std::string& title, int scale = 6);

}  // namespace dpga::data
