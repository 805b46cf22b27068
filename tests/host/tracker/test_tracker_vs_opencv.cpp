// The fixed-point tracker (target/src/tracker.cpp) against OpenCV: its pyramid and colour
// conversion are bit-identical to cv::pyrDown / cv::cvtColor, and on sequences with known
// sub-pixel motion its tracks agree with cv::calcOpticalFlowPyrLK (same window, levels and
// criteria) to a median <= 0.25 px, with a median error against the truth no more than 0.2 px
// worse than OpenCV's. Also statuses, bad input and buffer bounds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "dpga/dpga.h"
#include "synthetic_sequence.h"

namespace {

using dpga::TrackPoint;

constexpr int kW = 128, kH = 96;

int32_t to_q16(double v) { return static_cast<int32_t>(std::lround(v * 65536.0)); }
double from_q16(int32_t v) { return v / 65536.0; }

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The fixed-point tracker with a caller buffer that has guard bytes after it.
struct FixedTracker {
  explicit FixedTracker(const dpga::TrackerConfig& c) : config(c) {
    size = dpga::tracker_state_size(c);
    buffer.assign(size + kGuard, kGuardByte);
    EXPECT_EQ(dpga::tracker_init(&tracker, c, buffer.data(), size), dpga::kOk);
  }
  bool guards_intact() const {
    for (size_t i = size; i < buffer.size(); ++i)
      if (buffer[i] != kGuardByte) return false;
    return true;
  }
  static constexpr size_t kGuard = 64;
  static constexpr uint8_t kGuardByte = 0xA5;
  dpga::TrackerConfig config;
  dpga::Tracker tracker{};
  size_t size = 0;
  std::vector<uint8_t> buffer;
};

struct Comparison {
  std::vector<double> disagreement, err_fixed, err_cv;
  int lost_fixed = 0, lost_cv = 0, total = 0;
};

// Tracks a grid of points through `frames` frames moving by (vx, vy) px per frame, both
// trackers chaining their own estimates (as the annotator does); accumulates per-frame figures.
void run_sequence(uint32_t seed, double vx, double vy, int frames, Comparison* out) {
  const dpga::test::Texture texture(seed);
  dpga::TrackerConfig cfg = dpga::tracker_default_config(kW, kH);
  FixedTracker ft(cfg);
  std::vector<cv::Point2f> cv_pts;
  std::vector<TrackPoint> fx_pts;
  std::vector<cv::Point2f> truth0;
  for (double y = 16; y <= kH - 16; y += 12.7)
    for (double x = 16; x <= kW - 16; x += 13.3) {
      truth0.emplace_back(static_cast<float>(x), static_cast<float>(y));
      cv_pts.emplace_back(static_cast<float>(x), static_cast<float>(y));
      fx_pts.push_back({to_q16(x), to_q16(y)});
    }
  std::vector<uint8_t> prev = dpga::test::render(texture, kW, kH, 0, 0);
  ASSERT_EQ(dpga::tracker_set_reference(&ft.tracker, prev.data(), kW), dpga::kOk);
  std::vector<bool> alive_cv(truth0.size(), true), alive_fx(truth0.size(), true);
  for (int f = 1; f <= frames; ++f) {
    const std::vector<uint8_t> next = dpga::test::render(texture, kW, kH, vx * f, vy * f);
    cv::Mat pm(kH, kW, CV_8U, prev.data()), nm(kH, kW, CV_8U, const_cast<uint8_t*>(next.data()));
    std::vector<cv::Point2f> cv_next;
    std::vector<uchar> cv_status;
    std::vector<float> cv_err;
    cv::calcOpticalFlowPyrLK(pm, nm, cv_pts, cv_next, cv_status, cv_err, cv::Size(cfg.window, cfg.window),
                             cfg.max_level, cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01),
                             0, 1e-4);
    std::vector<TrackPoint> fx_next(fx_pts.size());
    std::vector<uint8_t> fx_status(fx_pts.size());
    std::vector<int32_t> fx_err(fx_pts.size());
    ASSERT_EQ(dpga::tracker_track(&ft.tracker, next.data(), kW, fx_pts.data(), fx_next.data(), fx_status.data(),
                                  fx_err.data(), static_cast<int32_t>(fx_pts.size())),
              dpga::kOk);
    for (size_t i = 0; i < truth0.size(); ++i) {
      const double tx = truth0[i].x + vx * f, ty = truth0[i].y + vy * f;
      const bool in_view = tx > 12 && tx < kW - 12 && ty > 12 && ty < kH - 12;
      if (!in_view) continue;
      ++out->total;
      alive_cv[i] = alive_cv[i] && cv_status[i];
      alive_fx[i] = alive_fx[i] && fx_status[i] == dpga::kTrackOk;
      out->lost_cv += !alive_cv[i];
      out->lost_fixed += !alive_fx[i];
      if (!alive_cv[i] || !alive_fx[i]) continue;
      const double fxx = from_q16(fx_next[i].x), fxy = from_q16(fx_next[i].y);
      out->disagreement.push_back(std::hypot(fxx - cv_next[i].x, fxy - cv_next[i].y));
      out->err_fixed.push_back(std::hypot(fxx - tx, fxy - ty));
      out->err_cv.push_back(std::hypot(cv_next[i].x - tx, cv_next[i].y - ty));
    }
    cv_pts = cv_next;
    fx_pts = fx_next;
    prev = next;
  }
  EXPECT_TRUE(ft.guards_intact());
}

}  // namespace

TEST(TrackerImage, PyrDownIsBitIdenticalToOpenCV) {
  std::mt19937 rng(5);
  for (int w : {8, 9, 17, 64, 128, 127}) {
    for (int h : {8, 11, 96, 33}) {
      std::vector<uint8_t> src(static_cast<size_t>(w) * h);
      for (auto& v : src) v = static_cast<uint8_t>(rng());
      const int dw = (w + 1) / 2, dh = (h + 1) / 2;
      std::vector<uint8_t> dst(static_cast<size_t>(dw) * dh);
      std::vector<uint16_t> row(w);
      ASSERT_EQ(dpga::pyr_down_u8(src.data(), w, h, w, dst.data(), dw, row.data()), dpga::kOk);
      cv::Mat ref;
      cv::pyrDown(cv::Mat(h, w, CV_8U, src.data()), ref, cv::Size(dw, dh));
      ASSERT_EQ(ref.cols, dw);
      for (int y = 0; y < dh; ++y)
        for (int x = 0; x < dw; ++x)
          ASSERT_EQ(dst[static_cast<size_t>(y) * dw + x], ref.at<uint8_t>(y, x)) << w << "x" << h << " at " << x << "," << y;
    }
  }
}

TEST(TrackerImage, RgbToGrayIsBitIdenticalToOpenCV) {
  std::mt19937 rng(6);
  const int w = 37, h = 23;
  std::vector<uint8_t> rgb(static_cast<size_t>(w) * h * 3), gray(static_cast<size_t>(w) * h);
  for (auto& v : rgb) v = static_cast<uint8_t>(rng());
  ASSERT_EQ(dpga::rgb_to_gray(rgb.data(), w, h, 3 * w, gray.data(), w), dpga::kOk);
  cv::Mat ref;
  cv::cvtColor(cv::Mat(h, w, CV_8UC3, rgb.data()), ref, cv::COLOR_RGB2GRAY);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) ASSERT_EQ(gray[static_cast<size_t>(y) * w + x], ref.at<uint8_t>(y, x));
}

TEST(TrackerVsOpenCV, SyntheticSequencesAgree) {
  Comparison c;
  // Slow sub-pixel drift, faster motion needing the pyramid, and a diagonal one.
  run_sequence(11, 0.37, -0.21, 10, &c);
  run_sequence(12, 2.6, 1.3, 8, &c);
  run_sequence(13, -4.3, 3.1, 6, &c);
  run_sequence(14, 0.05, 0.93, 10, &c);
  ASSERT_GT(c.disagreement.size(), 200u);
  const double dis = median(c.disagreement), ef = median(c.err_fixed), ec = median(c.err_cv);
  std::printf("tracker vs OpenCV: %zu comparisons, median disagreement %.4f px (p90 %.4f), median error "
              "fixed %.4f px, OpenCV %.4f px; lost fixed %d, OpenCV %d of %d\n",
              c.disagreement.size(), dis,
              [&] { auto v = c.disagreement; std::sort(v.begin(), v.end()); return v[v.size() * 9 / 10]; }(), ef, ec,
              c.lost_fixed, c.lost_cv, c.total);
  EXPECT_LE(dis, 0.25);
  EXPECT_LE(ef, ec + 0.2);
  EXPECT_LE(c.lost_fixed, c.lost_cv + c.total / 50);  // loses no more than OpenCV (+2 %)
}

TEST(TrackerStatus, LostOutOfImageAndLowTexture) {
  const dpga::test::Texture texture(21);
  dpga::TrackerConfig cfg = dpga::tracker_default_config(kW, kH);
  FixedTracker ft(cfg);
  std::vector<uint8_t> a = dpga::test::render(texture, kW, kH, 0, 0);
  // A flat square in the middle: no texture there.
  for (int y = 30; y < 70; ++y)
    for (int x = 40; x < 90; ++x) a[static_cast<size_t>(y) * kW + x] = 100;
  std::vector<uint8_t> b = a;
  ASSERT_EQ(dpga::tracker_set_reference(&ft.tracker, a.data(), kW), dpga::kOk);
  const TrackPoint pts[3] = {{to_q16(64), to_q16(50)}, {to_q16(-100), to_q16(10)}, {to_q16(20), to_q16(20)}};
  TrackPoint out[3];
  uint8_t st[3];
  ASSERT_EQ(dpga::tracker_track(&ft.tracker, b.data(), kW, pts, out, st, nullptr, 3), dpga::kOk);
  EXPECT_EQ(st[0], dpga::kTrackLostLowTexture);
  EXPECT_EQ(st[1], dpga::kTrackLostOutOfImage);
  EXPECT_EQ(st[2], dpga::kTrackOk);
  EXPECT_NEAR(from_q16(out[2].x), 20.0, 0.05);  // identical frames: stays put
  // OpenCV agrees on the flat point.
  std::vector<cv::Point2f> cp = {{64, 50}, {20, 20}}, cn;
  std::vector<uchar> cs;
  std::vector<float> ce;
  cv::calcOpticalFlowPyrLK(cv::Mat(kH, kW, CV_8U, a.data()), cv::Mat(kH, kW, CV_8U, b.data()), cp, cn, cs, ce,
                           cv::Size(21, 21), 3);
  EXPECT_EQ(cs[0], 0);
  EXPECT_EQ(cs[1], 1);
  // Residual check: the next frame is unrelated noise, so the match error is large.
  std::vector<uint8_t> noise(a.size());
  std::mt19937 rng(3);
  for (auto& v : noise) v = static_cast<uint8_t>(rng());
  FixedTracker strict(cfg);
  strict.tracker.config.max_error_q8 = 10 * 256;
  ASSERT_EQ(dpga::tracker_set_reference(&strict.tracker, a.data(), kW), dpga::kOk);
  int32_t err[3];
  ASSERT_EQ(dpga::tracker_track(&strict.tracker, noise.data(), kW, pts, out, st, err, 3), dpga::kOk);
  EXPECT_EQ(st[2], dpga::kTrackLostHighError);
  EXPECT_GT(err[2], 10 * 256);
}

TEST(TrackerStatus, ErrorMatchesOpenCV) {
  const dpga::test::Texture texture(31);
  dpga::TrackerConfig cfg = dpga::tracker_default_config(kW, kH);
  FixedTracker ft(cfg);
  const std::vector<uint8_t> a = dpga::test::render(texture, kW, kH, 0, 0);
  const std::vector<uint8_t> b = dpga::test::render(texture, kW, kH, 0.6, 0.3);
  ASSERT_EQ(dpga::tracker_set_reference(&ft.tracker, a.data(), kW), dpga::kOk);
  std::vector<cv::Point2f> cp = {{40, 40}, {80, 50}, {60, 70}}, cn;
  std::vector<TrackPoint> fp;
  for (auto& p : cp) fp.push_back({to_q16(p.x), to_q16(p.y)});
  std::vector<TrackPoint> out(3);
  uint8_t st[3];
  int32_t err[3];
  ASSERT_EQ(dpga::tracker_track(&ft.tracker, b.data(), kW, fp.data(), out.data(), st, err, 3), dpga::kOk);
  std::vector<uchar> cs;
  std::vector<float> ce;
  cv::calcOpticalFlowPyrLK(cv::Mat(kH, kW, CV_8U, const_cast<uint8_t*>(a.data())),
                           cv::Mat(kH, kW, CV_8U, const_cast<uint8_t*>(b.data())), cp, cn, cs, ce, cv::Size(21, 21), 3);
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(st[i], dpga::kTrackOk);
    ASSERT_EQ(cs[i], 1);
    EXPECT_NEAR(err[i] / 256.0, ce[i], 0.15) << i;
  }
}

TEST(TrackerApi, BadInputGetsDistinctStatuses) {
  dpga::TrackerConfig cfg = dpga::tracker_default_config(kW, kH);
  const size_t size = dpga::tracker_state_size(cfg);
  ASSERT_GT(size, 0u);
  std::vector<uint8_t> buf(size + 1);
  dpga::Tracker t{};
  EXPECT_EQ(dpga::tracker_init(nullptr, cfg, buf.data(), size), dpga::kErrNullPointer);
  EXPECT_EQ(dpga::tracker_init(&t, cfg, buf.data(), size - 1), dpga::kErrBufferTooSmall);
  dpga::TrackerConfig bad = cfg;
  bad.window = 20;  // even
  EXPECT_EQ(dpga::tracker_init(&t, bad, buf.data(), size), dpga::kErrInvalidArgument);
  EXPECT_EQ(dpga::tracker_state_size(bad), 0u);
  bad = cfg;
  bad.width = 100000;
  EXPECT_EQ(dpga::tracker_init(&t, bad, buf.data(), size), dpga::kErrInvalidArgument);
  std::vector<uint8_t> img(static_cast<size_t>(kW) * kH, 7);
  TrackPoint p{0, 0}, q;
  uint8_t st;
  EXPECT_EQ(dpga::tracker_track(&t, img.data(), kW, &p, &q, &st, nullptr, 1), dpga::kErrNotInitialized);
  // Unaligned buffer start is fine (the layout aligns itself within the size it asked for).
  ASSERT_EQ(dpga::tracker_init(&t, cfg, buf.data() + 1, size), dpga::kOk);
  EXPECT_EQ(dpga::tracker_track(&t, img.data(), kW, &p, &q, &st, nullptr, 1), dpga::kErrNoReference);
  EXPECT_EQ(dpga::tracker_set_reference(&t, img.data(), kW - 1), dpga::kErrInvalidArgument);
  ASSERT_EQ(dpga::tracker_set_reference(&t, img.data(), kW), dpga::kOk);
  EXPECT_EQ(dpga::tracker_track(&t, img.data(), kW, nullptr, &q, &st, nullptr, 1), dpga::kErrNullPointer);
  EXPECT_EQ(dpga::tracker_track(&t, img.data(), kW, &p, &q, &st, nullptr, -1), dpga::kErrInvalidArgument);
  // Extreme coordinates saturate to a lost status, never UB.
  TrackPoint extreme[2] = {{INT32_MAX, INT32_MIN}, {INT32_MIN, INT32_MAX}};
  uint8_t st2[2];
  EXPECT_EQ(dpga::tracker_track(&t, img.data(), kW, extreme, extreme, st2, nullptr, 2), dpga::kOk);
  EXPECT_EQ(st2[0], dpga::kTrackLostOutOfImage);
  EXPECT_EQ(st2[1], dpga::kTrackLostOutOfImage);
  EXPECT_EQ(dpga::tracker_levels(cfg), 3);  // 128x96, window 21: 64x48, 32x24, then 16x12 <= 21
  EXPECT_STREQ(dpga::status_name(dpga::kErrBufferTooSmall), "buffer too small");
}

TEST(TrackerRobustness, RandomConfigsImagesAndPointsStayDefined) {
  // Random valid configs (small images, every window/level/iteration setting), random or flat
  // images, points anywhere including the int32 extremes: every call returns kOk, every status
  // is one of the four, and the bytes after the state buffer are untouched. Run under ASan +
  // UBSan (DPGA_SANITIZE=ON) this is the tracker's fuzz test.
  std::mt19937 rng(77);
  for (int iter = 0; iter < 300; ++iter) {
    dpga::TrackerConfig cfg = dpga::tracker_default_config(8 + static_cast<int>(rng() % 90), 8 + static_cast<int>(rng() % 70));
    cfg.window = 3 + 2 * static_cast<int>(rng() % 15);
    cfg.max_level = static_cast<int>(rng() % dpga::kTrackerMaxLevels);
    cfg.max_iterations = 1 + static_cast<int>(rng() % 100);
    cfg.epsilon_q16 = static_cast<int32_t>(rng() % (10 * 65536));
    cfg.min_eig_q20 = static_cast<int32_t>(rng() % 2000);
    cfg.max_error_q8 = static_cast<int32_t>(rng() % (64 * 256));
    FixedTracker ft(cfg);
    ASSERT_GT(ft.size, 0u);
    std::vector<uint8_t> a(static_cast<size_t>(cfg.width) * cfg.height), b(a.size());
    const int kind = static_cast<int>(rng() % 3);
    for (size_t i = 0; i < a.size(); ++i) {
      a[i] = kind == 0 ? 90 : static_cast<uint8_t>(rng());
      b[i] = kind == 2 ? static_cast<uint8_t>(rng()) : a[(i + 1) % a.size()];
    }
    ASSERT_EQ(dpga::tracker_set_reference(&ft.tracker, a.data(), cfg.width), dpga::kOk);
    std::vector<TrackPoint> p(6), q(6);
    for (auto& pt : p) {
      const uint32_t r = rng() % 4;
      pt.x = r == 0 ? static_cast<int32_t>(rng()) : static_cast<int32_t>(rng() % (cfg.width * 65536 * 2)) - cfg.width * 32768;
      pt.y = r == 1 ? static_cast<int32_t>(rng()) : static_cast<int32_t>(rng() % (cfg.height * 65536 * 2)) - cfg.height * 32768;
    }
    p[0] = {INT32_MIN, INT32_MIN};
    p[1] = {INT32_MAX, INT32_MAX};
    std::vector<uint8_t> st(6);
    std::vector<int32_t> err(6);
    for (int f = 0; f < 2; ++f) {
      ASSERT_EQ(dpga::tracker_track(&ft.tracker, (f == 0 ? b : a).data(), cfg.width, p.data(), q.data(), st.data(),
                                    err.data(), 6),
                dpga::kOk);
      for (uint8_t s : st) ASSERT_LE(s, dpga::kTrackLostHighError);
      for (int32_t e : err) ASSERT_GE(e, 0);
      p = q;
    }
    ASSERT_TRUE(ft.guards_intact()) << "iteration " << iter;
  }
}
