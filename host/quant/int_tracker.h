#pragma once
// Host integer reference of the target's fixed-point pyramidal Lucas-Kanade tracker (issue 4,
// acceptance 1): written from docs/fixed-point.md §5 (rgb_to_gray, pyr_down_u8) and §6 (the
// tracker) with std containers and int64, sharing no code with target/. The target's positions,
// statuses and residuals must equal this reference bit for bit (tests/host/quant/test_int_tracker).
//
// Conventions: points are Q16.16 pixels with pixel centres at integer coordinates; images are
// 8-bit grey, row-major, tightly packed (stride = width).
#include <cstdint>
#include <utility>
#include <vector>

namespace dpga::quant {

// The tracker's parameters, same meaning and ranges as the target's dpga::TrackerConfig.
struct IntTrackerConfig {
  int width = 0;           // level-0 size, 8..4096
  int height = 0;
  int max_level = 0;       // OpenCV maxLevel, 0..7; reduced so every level is larger than the window
  int window = 0;          // window side, odd, 3..31
  int max_iterations = 0;  // per level, 1..100
  int epsilon_q16 = 0;     // stop when |delta| <= epsilon (Q16 pixels)
  int min_eig_q20 = 0;     // OpenCV minEigThreshold * 2^20
  int max_error_q8 = 0;    // lost if the mean |J - I| (grey levels * 256) exceeds it; 0 = no check
};

// OpenCV's defaults as the target's tracker_default_config: window 21, maxLevel 3, 30 iterations,
// epsilon 0.01 px, minEig 1e-4, residual check at 48 grey levels.
IntTrackerConfig int_tracker_default_config(int width, int height);

// Pyramid levels a config uses (buildOpticalFlowPyramid's rule, docs/fixed-point.md §6).
// Throws dpga::Error on an invalid config.
int int_tracker_levels(const IntTrackerConfig& config);

// BT.601 grey of interleaved RGB (width x height, tightly packed), §5.
std::vector<uint8_t> rgb_to_gray_ref(const uint8_t* rgb, int width, int height);

// One pyramid step (5x5 binomial, BORDER_REFLECT_101), §5; dst is ((w + 1) / 2) x ((h + 1) / 2).
std::vector<uint8_t> pyr_down_ref(const std::vector<uint8_t>& src, int width, int height);

// The policy's template check (docs/fixed-point.md 6.1): the side x side patch around the pixel
// nearest to (x_q16, y_q16), border pixels repeated, and the Q15 NCC of two patches of one size
// (0 if either is flat). Throws dpga::Error on a side outside 3..15 or not odd, or on patches of
// different sizes.
std::vector<uint8_t> template_patch_ref(const uint8_t* gray, int width, int height, int32_t x_q16, int32_t y_q16,
                                        int side);
int32_t patch_ncc_q15_ref(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b);

class IntTracker {
 public:
  // Values of the target's TrackStatus.
  enum Status : uint8_t { kOk = 0, kLostOutOfImage = 1, kLostLowTexture = 2, kLostHighError = 3, kLostOcclusion = 4 };

  struct Result {
    int32_t x_q16 = 0;  // updated position (its last estimate if lost)
    int32_t y_q16 = 0;
    uint8_t status = kOk;
    int32_t error_q8 = 0;  // mean |J - I| over the window at level 0, grey levels * 256; 0 if not computed
  };

  // Throws dpga::Error on an invalid config.
  explicit IntTracker(const IntTrackerConfig& config);

  // Makes `gray` (width x height) the reference frame.
  void set_reference(const uint8_t* gray);

  // Tracks every point from the reference to `gray`, then makes `gray` the reference, exactly like
  // the target's tracker_track. Throws dpga::Error without a reference.
  std::vector<Result> track(const uint8_t* gray, const std::vector<std::pair<int32_t, int32_t>>& prev_q16);

  int levels() const { return static_cast<int>(level_size_.size()); }
  const IntTrackerConfig& config() const { return config_; }

 private:
  // One pyramid level of a frame: pixels and (reference only) Scharr gradients on the grid.
  struct Level {
    int width = 0, height = 0;
    std::vector<uint8_t> pixels;
    std::vector<int32_t> grad_x, grad_y;  // [height][width]
  };
  using Pyramid = std::vector<Level>;

  Pyramid build_pyramid(const uint8_t* gray, bool with_gradients) const;
  Result track_point(const Pyramid& prev, const Pyramid& next, int64_t px, int64_t py) const;

  IntTrackerConfig config_;
  std::vector<std::pair<int, int>> level_size_;
  Pyramid reference_;
  bool has_reference_ = false;
};

}  // namespace dpga::quant
