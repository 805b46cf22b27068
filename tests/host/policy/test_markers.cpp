// Marker overlays of the mop-* baselines.
#include <gtest/gtest.h>

#include <vector>

#include "policy/markers.h"
#include "test_models_fixture.h"
#include "util/error.h"

using namespace dpga;
using namespace dpga::policy;

namespace {

constexpr int W = 40, H = 30;

std::vector<uint8_t> gray_frame() { return std::vector<uint8_t>(W * H * 3, 100); }

bool is_color(const std::vector<uint8_t>& f, int x, int y, std::array<uint8_t, 3> c) {
  const uint8_t* p = &f[(y * W + x) * 3];
  return p[0] == c[0] && p[1] == c[1] && p[2] == c[2];
}

TEST(Markers, BoxIsAnOutlineAndPointIsADisc) {
  const MarkerStyle s{4, 1, 2};
  const double kp[4] = {10.0, 12.0, 30.0, 20.0};
  auto box = gray_frame();
  draw_markers_hwc(box.data(), W, H, kp, nullptr, 2, MarkerKind::kBox, s);
  const auto red = marker_color(0), orange = marker_color(1);
  EXPECT_TRUE(is_color(box, 6, 12, red));    // left edge
  EXPECT_TRUE(is_color(box, 14, 8, red));    // top-right corner
  EXPECT_FALSE(is_color(box, 10, 12, red));  // centre stays free: an outline
  EXPECT_FALSE(is_color(box, 5, 12, red));   // outside
  EXPECT_TRUE(is_color(box, 34, 24, orange));
  int red_px = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) red_px += is_color(box, x, y, red);
  EXPECT_EQ(red_px, 9 * 9 - 7 * 7);

  auto dot = gray_frame();
  draw_markers_hwc(dot.data(), W, H, kp, nullptr, 2, MarkerKind::kPoint, s);
  EXPECT_TRUE(is_color(dot, 10, 12, red));
  EXPECT_TRUE(is_color(dot, 12, 12, red));
  EXPECT_FALSE(is_color(dot, 12, 14, red));  // outside radius 2 (distance sqrt 8)
  int dot_px = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) dot_px += is_color(dot, x, y, red);
  EXPECT_EQ(dot_px, 13);  // lattice points with x^2 + y^2 <= 4
}

TEST(Markers, ClippedAndInvalidDrawNothingOutside) {
  const MarkerStyle s{4, 1, 2};
  const double kp[4] = {-1.0, 0.0, 20.0, 15.0};
  const uint8_t valid[2] = {1, 0};
  auto f = gray_frame();
  draw_markers_hwc(f.data(), W, H, kp, valid, 2, MarkerKind::kBox, s);  // must not write out of bounds
  EXPECT_TRUE(is_color(f, 3, 0, marker_color(0)));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) EXPECT_FALSE(is_color(f, x, y, marker_color(1)));
}

TEST(Markers, FloatChwEqualsConvertedUint8) {
  const MarkerStyle s = default_marker_style(W);
  const double kp[6] = {5.3, 7.8, 20.0, 29.4, 39.0, 3.0};
  for (MarkerKind kind : {MarkerKind::kBox, MarkerKind::kPoint}) {
    auto f = gray_frame();
    std::vector<float> chw(3 * W * H);
    for (int c = 0; c < 3; ++c)
      for (int i = 0; i < W * H; ++i) chw[c * W * H + i] = static_cast<float>(f[i * 3 + c] / 127.5 - 1.0);
    draw_markers_hwc(f.data(), W, H, kp, nullptr, 3, kind, s);
    draw_markers_chw(chw.data(), W, H, kp, nullptr, 3, kind, s);
    for (int c = 0; c < 3; ++c)
      for (int i = 0; i < W * H; ++i)
        ASSERT_EQ(chw[c * W * H + i], static_cast<float>(f[i * 3 + c] / 127.5 - 1.0));
  }
}

TEST(Markers, BatchUsesItsOwnKeypoints) {
  const PolicyConfig cfg = test::tiny_config();
  Batch b = test::random_batch(cfg, 2, 3);
  const Batch before = b;
  apply_markers(b, cfg, marker_kind(Variant::kMopPoint));
  // The pixel under keypoint 0 of frame 0 is now red.
  const int Wc = cfg.image_width, Hc = cfg.image_height;
  const long x = std::lround(unit_to_pixel(b.keypoints[0], Wc)), y = std::lround(unit_to_pixel(b.keypoints[1], Hc));
  if (b.kp_valid[0] > 0.5f) {
    EXPECT_EQ(b.images[y * Wc + x], 1.0f);
    EXPECT_EQ(b.images[Wc * Hc + y * Wc + x], -1.0f);
  }
  EXPECT_NE(b.images, before.images);
  EXPECT_EQ(b.state, before.state);
  EXPECT_THROW(marker_kind(Variant::kDefault), Error);
  Batch nokp = before;
  nokp.keypoints.clear();
  EXPECT_THROW(apply_markers(nokp, cfg, MarkerKind::kBox), Error);
}

}  // namespace
