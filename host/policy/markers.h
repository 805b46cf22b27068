#pragma once
// Marker overlay prompting (MOP, paper appendix; Muttaqien et al.): coloured markers drawn at the
// keypoint locations onto the images the `dp` network sees, in training (annotated keypoints)
// and at rollout (tracked / clicked keypoints).
//   box   = a square outline centred on the keypoint (MOP-Box, "rectangular regions")
//   point = a filled dot (MOP-Point)
// One fixed colour per keypoint index: 0 red, 1 orange (the paper's ring point and goal pole),
// then blue, magenta, cyan, yellow, white, purple (cycling).
// Coordinates are pixels (x = column, y = row, pixel centres at integers), as the dataset stores
// them. Markers are clipped to the image; invalid keypoints draw nothing. Drawing on a uint8 HWC
// frame and converting it (x / 127.5 - 1) gives exactly the float CHW result.
#include <array>
#include <cstdint>

#include "policy/config.h"
#include "policy/training_data.h"

namespace dpga::policy {

enum class MarkerKind { kBox, kPoint };

struct MarkerStyle {
  int box_half = 6;    // box: half side length (pixels from the centre to the outline)
  int thickness = 1;   // box: outline width, drawn inwards
  int dot_radius = 3;  // point: disc radius
};

// Scaled with the image width: 128 px -> box half 6, thickness 1, dot radius 3.
MarkerStyle default_marker_style(int width);
std::array<uint8_t, 3> marker_color(int k);
// mop-box -> kBox, mop-point -> kPoint; throws dpga::Error for other variants.
MarkerKind marker_kind(Variant v);

// keypoints [K, 2] pixels; valid [K] (nullptr = all valid).
void draw_markers_hwc(uint8_t* rgb /* [H, W, 3] */, int W, int H, const double* keypoints, const uint8_t* valid,
                      int K, MarkerKind kind, const MarkerStyle& style);
void draw_markers_chw(float* img /* [3, H, W] in [-1, 1] */, int W, int H, const double* keypoints,
                      const uint8_t* valid, int K, MarkerKind kind, const MarkerStyle& style);

// Draws on every image of a training batch from its own keypoints (unit coordinates) and
// kp_valid: images [B, To, C, 3, H, W], keypoints [B, To, C, K, 2].
void apply_markers(Batch& batch, const PolicyConfig& cfg, MarkerKind kind);

}  // namespace dpga::policy
