// The host integer tracker reference (host/quant/int_tracker) against the target library's
// fixed-point tracker: every position, status and error_q8 must be equal, exactly, on synthetic
// sequences (sub-pixel motion, large jumps, points near and outside the border, flat and faint
// regions, pure noise, extreme inputs, several configs) and on expert demonstrations recorded here
// (ring, particle). Both trackers follow their own outputs from frame to frame, so one differing
// rounding anywhere makes the tracks (and this test) differ.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "../tracker/synthetic_sequence.h"
#include "data/episode.h"
#include "dpga/dpga.h"
#include "quant/int_tracker.h"
#include "sim/record.h"
#include "util/error.h"

namespace dpga::quant {
namespace {

using Points = std::vector<std::pair<int32_t, int32_t>>;
using Frame = std::vector<uint8_t>;

TrackerConfig to_target(const IntTrackerConfig& c) {
  TrackerConfig t;
  t.width = c.width;
  t.height = c.height;
  t.max_level = c.max_level;
  t.window = c.window;
  t.max_iterations = c.max_iterations;
  t.epsilon_q16 = c.epsilon_q16;
  t.min_eig_q20 = c.min_eig_q20;
  t.max_error_q8 = c.max_error_q8;
  return t;
}

// The target tracker behind the same interface as IntTracker.
class TargetTracker {
 public:
  explicit TargetTracker(const IntTrackerConfig& c) : config_(to_target(c)), state_(tracker_state_size(config_)) {
    EXPECT_EQ(tracker_init(&tracker_, config_, state_.data(), state_.size()), kOk);
  }
  void set_reference(const uint8_t* gray) { EXPECT_EQ(tracker_set_reference(&tracker_, gray, config_.width), kOk); }
  std::vector<IntTracker::Result> track(const uint8_t* gray, const Points& prev) {
    const int n = static_cast<int>(prev.size());
    std::vector<TrackPoint> p(n), next(n);
    for (int i = 0; i < n; ++i) p[i] = {prev[i].first, prev[i].second};
    std::vector<uint8_t> status(n);
    std::vector<int32_t> error(n);
    EXPECT_EQ(tracker_track(&tracker_, gray, config_.width, p.data(), next.data(), status.data(), error.data(), n), kOk);
    std::vector<IntTracker::Result> out(n);
    for (int i = 0; i < n; ++i) out[i] = {next[i].x, next[i].y, status[i], error[i]};
    return out;
  }

 private:
  TrackerConfig config_;
  std::vector<uint8_t> state_;
  Tracker tracker_;
};

constexpr int32_t kGuessBound = 1 << 29;  // §6: inputs and every level's guess are clamped to +-8192 px

struct Tally {
  int compared = 0, mismatched = 0;
  int by_status[4] = {0, 0, 0, 0};
  int at_bound = 0;      // reference results with a coordinate exactly at +-2^29 (the clamp)
  int beyond_bound = 0;  // reference results outside +-2^29: must never happen
};

// Runs both trackers through `frames`. `tracks` are followed from frame 0 on each tracker's own
// outputs; `probes` are tracked afresh from the same input positions on every frame pair.
void compare_sequence(const std::string& name, const IntTrackerConfig& cfg, const std::vector<Frame>& frames,
                      const Points& tracks, const Points& probes, Tally* tally) {
  IntTracker ref(cfg);
  TargetTracker tgt(cfg);
  ref.set_reference(frames[0].data());
  tgt.set_reference(frames[0].data());
  Points ref_tracks = tracks, tgt_tracks = tracks;
  for (size_t t = 1; t < frames.size(); ++t) {
    Points ref_in = ref_tracks, tgt_in = tgt_tracks;
    ref_in.insert(ref_in.end(), probes.begin(), probes.end());
    tgt_in.insert(tgt_in.end(), probes.begin(), probes.end());
    const std::vector<IntTracker::Result> r = ref.track(frames[t].data(), ref_in);
    const std::vector<IntTracker::Result> g = tgt.track(frames[t].data(), tgt_in);
    ASSERT_EQ(r.size(), g.size());
    for (size_t i = 0; i < r.size(); ++i) {
      ++tally->compared;
      if (r[i].status < 4) ++tally->by_status[r[i].status];
      const int64_t ax = std::abs(int64_t{r[i].x_q16}), ay = std::abs(int64_t{r[i].y_q16});
      if (ax > kGuessBound || ay > kGuessBound) ++tally->beyond_bound;
      if (ax == kGuessBound || ay == kGuessBound) ++tally->at_bound;
      const bool same = r[i].x_q16 == g[i].x_q16 && r[i].y_q16 == g[i].y_q16 && r[i].status == g[i].status &&
                        r[i].error_q8 == g[i].error_q8;
      if (same) continue;
      if (++tally->mismatched <= 8)
        ADD_FAILURE() << name << " frame " << t << (i < tracks.size() ? " track " : " probe ")
                      << (i < tracks.size() ? i : i - tracks.size()) << " from (" << ref_in[i].first << ", "
                      << ref_in[i].second << ") / (" << tgt_in[i].first << ", " << tgt_in[i].second
                      << "): reference (" << r[i].x_q16 << ", " << r[i].y_q16 << ") status " << int(r[i].status)
                      << " err " << r[i].error_q8 << ", target (" << g[i].x_q16 << ", " << g[i].y_q16 << ") status "
                      << int(g[i].status) << " err " << g[i].error_q8;
    }
    for (size_t i = 0; i < tracks.size(); ++i) {
      ref_tracks[i] = {r[i].x_q16, r[i].y_q16};
      tgt_tracks[i] = {g[i].x_q16, g[i].y_q16};
    }
  }
}

int32_t q16(double px) { return static_cast<int32_t>(std::lround(px * 65536.0)); }

// Grid of points from `lo` to `hi` (pixels, both axes scaled to the image), with random Q16
// fractions, so windows start inside, across and beyond every border.
Points point_grid(int w, int h, int nx, int ny, double margin, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int32_t> frac(0, 65535);
  Points p;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = -margin + (w - 1 + 2 * margin) * i / (nx - 1);
      const double y = -margin + (h - 1 + 2 * margin) * j / (ny - 1);
      p.push_back({q16(std::floor(x)) + frac(rng), q16(std::floor(y)) + frac(rng)});
    }
  return p;
}

// Textured frames translated by a per-frame offset (sub-pixel drift plus the given jumps).
std::vector<Frame> textured_sequence(uint32_t seed, int w, int h, int frames, double step_x, double step_y,
                                     const std::vector<std::pair<int, double>>& jumps) {
  const test::Texture tex(seed);
  std::vector<Frame> out;
  double ox = 0, oy = 0;
  for (int t = 0; t < frames; ++t) {
    for (const auto& [at, size] : jumps)
      if (at == t) {
        ox += size;
        oy -= 0.6 * size;
      }
    out.push_back(test::render(tex, w, h, ox, oy));
    ox += step_x;
    oy += step_y;
  }
  return out;
}

// Stripes and a slanted step edge on alternate frames, moving by 0.43 px a frame: windows whose
// gradient matrix is almost rank one.
std::vector<Frame> degenerate_sequence(int w, int h, int frames) {
  std::vector<Frame> out;
  for (int t = 0; t < frames; ++t) {
    Frame f(static_cast<size_t>(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const double edge = (x - 0.43 * t) * 0.9 + 0.013 * y;
        const double v = t % 2 ? 128 + 90 * std::sin(0.7 * edge) : (edge > w / 2 ? 200.0 : 40.0) + 0.02 * y;
        f[static_cast<size_t>(y) * w + x] = static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
      }
    out.push_back(f);
  }
  return out;
}

// Flattens a rectangle of every frame to one grey value (low texture), and adds a faint
// one-grey-level ramp in another (texture at the min-eigenvalue threshold).
void add_flat_regions(std::vector<Frame>* frames, int w, int h) {
  for (Frame& f : *frames)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        uint8_t& v = f[static_cast<size_t>(y) * w + x];
        if (x < w / 3 && y < h / 2) v = 90;
        if (x >= 2 * w / 3 && y >= h / 2) v = static_cast<uint8_t>(140 + ((x / 7 + y / 5) & 1));
      }
}

TEST(IntTracker, ImageHelpersMatchTheTarget) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> byte(0, 255);
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{8, 8}, {9, 13}, {128, 96}, {127, 95}, {33, 2}, {1, 5}}) {
    std::vector<uint8_t> rgb(static_cast<size_t>(w) * h * 3);
    for (auto& v : rgb) v = static_cast<uint8_t>(byte(rng));
    std::vector<uint8_t> gray(static_cast<size_t>(w) * h);
    ASSERT_EQ(rgb_to_gray(rgb.data(), w, h, 3 * w, gray.data(), w), kOk);
    EXPECT_EQ(rgb_to_gray_ref(rgb.data(), w, h), gray) << w << "x" << h;
    const int dw = (w + 1) / 2, dh = (h + 1) / 2;
    std::vector<uint8_t> down(static_cast<size_t>(dw) * dh);
    std::vector<uint16_t> scratch(w);
    ASSERT_EQ(pyr_down_u8(gray.data(), w, h, w, down.data(), dw, scratch.data()), kOk);
    EXPECT_EQ(pyr_down_ref(gray, w, h), down) << w << "x" << h;
  }
  // Saturated corners of the weights: white, black and pure channels.
  const uint8_t rgb[] = {255, 255, 255, 0, 0, 0, 255, 0, 0, 0, 255, 0, 0, 0, 255, 1, 2, 3};
  std::vector<uint8_t> gray(6);
  ASSERT_EQ(rgb_to_gray(rgb, 6, 1, 18, gray.data(), 6), kOk);
  EXPECT_EQ(rgb_to_gray_ref(rgb, 6, 1), gray);
}

TEST(IntTracker, DefaultConfigAndLevelsMatchTheTarget) {
  const IntTrackerConfig c = int_tracker_default_config(128, 96);
  const TrackerConfig t = tracker_default_config(128, 96);
  EXPECT_EQ(c.width, t.width);
  EXPECT_EQ(c.height, t.height);
  EXPECT_EQ(c.max_level, t.max_level);
  EXPECT_EQ(c.window, t.window);
  EXPECT_EQ(c.max_iterations, t.max_iterations);
  EXPECT_EQ(c.epsilon_q16, t.epsilon_q16);
  EXPECT_EQ(c.min_eig_q20, t.min_eig_q20);
  EXPECT_EQ(c.max_error_q8, t.max_error_q8);
  for (int w : {8, 21, 22, 43, 44, 45, 87, 128, 320, 4096})
    for (int h : {8, 23, 44, 96, 224})
      for (int win : {3, 5, 21, 31})
        for (int ml = 0; ml <= 7; ++ml) {
          IntTrackerConfig cfg = int_tracker_default_config(w, h);
          cfg.window = win;
          cfg.max_level = ml;
          EXPECT_EQ(int_tracker_levels(cfg), tracker_levels(to_target(cfg))) << w << "x" << h << " w" << win << " l" << ml;
        }
  IntTrackerConfig bad = c;
  bad.window = 4;
  EXPECT_THROW(IntTracker{bad}, Error);
  IntTracker no_reference(c);
  const std::vector<uint8_t> frame(128 * 96, 7);
  EXPECT_THROW(no_reference.track(frame.data(), {{0, 0}}), Error);
}

TEST(IntTracker, EqualsTheTargetOnSyntheticSequences) {
  const int w = 128, h = 96;
  Tally tally;
  const Points tracks = point_grid(w, h, 9, 7, 14.0, 11);
  const Points probes = point_grid(w, h, 12, 9, 40.0, 12);

  // Sub-pixel drift with two large jumps (9 px, then 26 px: beyond the window at level 0).
  std::vector<Frame> drift = textured_sequence(7, w, h, 14, 0.37, -0.23, {{5, 9.3}, {10, -26.0}});
  compare_sequence("drift default", int_tracker_default_config(w, h), drift, tracks, probes, &tally);

  std::vector<Frame> flat = textured_sequence(8, w, h, 8, -0.61, 0.44, {{4, 4.7}});
  add_flat_regions(&flat, w, h);
  compare_sequence("flat default", int_tracker_default_config(w, h), flat, tracks, probes, &tally);

  // Other configurations: no pyramid, small / large windows, one iteration, epsilon 0 (until
  // max_iterations or the oscillation test), a tight residual check, another texture threshold.
  struct Variant {
    const char* name;
    int max_level, window, max_iterations, epsilon_q16, min_eig_q20, max_error_q8;
  };
  const Variant variants[] = {
      {"level0 w7", 0, 7, 30, 655, 105, 12288}, {"w3", 3, 3, 30, 655, 105, 12288},
      {"w31 l5", 5, 31, 30, 655, 105, 12288},   {"one iteration", 3, 21, 1, 655, 105, 12288},
      {"epsilon 0", 3, 21, 100, 0, 105, 12288}, {"tight residual", 3, 15, 30, 655, 105, 300},
      {"no checks", 2, 11, 20, 100, 0, 0},      {"high min eig", 3, 21, 30, 655, 20000, 12288},
  };
  for (const Variant& v : variants) {
    IntTrackerConfig cfg = int_tracker_default_config(w, h);
    cfg.max_level = v.max_level;
    cfg.window = v.window;
    cfg.max_iterations = v.max_iterations;
    cfg.epsilon_q16 = v.epsilon_q16;
    cfg.min_eig_q20 = v.min_eig_q20;
    cfg.max_error_q8 = v.max_error_q8;
    compare_sequence(std::string(v.name) + " drift", cfg, drift, tracks, probes, &tally);
    compare_sequence(std::string(v.name) + " flat", cfg, flat, tracks, probes, &tally);
  }

  // Odd sizes (odd pyramid levels) and a larger frame.
  for (const auto& [ow, oh] : std::vector<std::pair<int, int>>{{101, 77}, {320, 224}}) {
    const std::vector<Frame> seq = textured_sequence(9, ow, oh, 6, 0.81, 0.52, {{3, 13.0}});
    compare_sequence(std::to_string(ow) + "x" + std::to_string(oh), int_tracker_default_config(ow, oh), seq,
                     point_grid(ow, oh, 8, 6, 12.0, 13), point_grid(ow, oh, 8, 6, 30.0, 14), &tally);
  }

  // Pure noise (no coherent motion: large residuals, erratic steps) and a constant frame.
  {
    std::mt19937 rng(5);
    std::uniform_int_distribution<int> byte(0, 255);
    std::vector<Frame> noise(5, Frame(static_cast<size_t>(w) * h));
    for (Frame& f : noise)
      for (auto& v : f) v = static_cast<uint8_t>(byte(rng));
    noise.push_back(Frame(static_cast<size_t>(w) * h, 77));
    compare_sequence("noise", int_tracker_default_config(w, h), noise, tracks, probes, &tally);
  }

  // Near-degenerate windows (straight stripes and one slanted edge: G almost rank one) with
  // the texture checks off, so the solve's steps grow until they saturate at 2048 px; deep
  // pyramids double such a step at every level below. 320x224 w3 l7 (7 levels) is the case whose
  // unclamped int64 guess reached y = -2 220 534 080, past int32: the clamp must catch it.
  const int at_bound_before = tally.at_bound;
  for (const auto& [dw, dh, win, levels] :
       std::vector<std::tuple<int, int, int, int>>{{w, h, 3, 3}, {w, h, 5, 3}, {w, h, 21, 3}, {320, 224, 11, 7},
                                                   {320, 224, 5, 7}, {320, 224, 3, 7}}) {
    IntTrackerConfig cfg = int_tracker_default_config(dw, dh);
    cfg.window = win;
    cfg.max_level = levels;
    cfg.min_eig_q20 = 0;
    cfg.max_error_q8 = 0;
    compare_sequence("degenerate " + std::to_string(dw) + "x" + std::to_string(dh) + " w" + std::to_string(win), cfg,
                     degenerate_sequence(dw, dh, 6), point_grid(dw, dh, 9, 7, 14.0, 15),
                     point_grid(dw, dh, 12, 9, 40.0, 16), &tally);
  }
  const int degenerate_at_bound = tally.at_bound - at_bound_before;
  EXPECT_GT(degenerate_at_bound, 0) << "no degenerate track reached the +-2^29 guess clamp";

  // Extreme inputs: clamped to +-8192 px, far outside, exactly on the bounds of the window check.
  {
    const int hw = 10;
    const Points extreme = {{INT32_MIN, INT32_MIN}, {INT32_MAX, INT32_MAX}, {INT32_MIN, 0},  {0, INT32_MAX},
                            {1 << 29, -(1 << 29)},  {(1 << 29) + 1, 5},    {q16(-hw - 21), q16(40)},
                            {q16(-hw - 21) - 1, q16(40)}, {q16(w + hw - 1), q16(40)}, {q16(w + hw), q16(40)},
                            {q16(60), q16(-hw - 21)}, {q16(60), q16(h + hw - 1)}, {q16(60), q16(h + hw)},
                            {0, 0}, {q16(w - 1), q16(h - 1)}};
    compare_sequence("extreme", int_tracker_default_config(w, h), drift, extreme, extreme, &tally);
  }

  std::printf("synthetic: %d comparisons, %d differ; reference statuses ok %d, out of image %d, low texture %d, "
              "high error %d; %d results at the +-2^29 clamp (%d of them degenerate), %d beyond it\n",
              tally.compared, tally.mismatched, tally.by_status[0], tally.by_status[1], tally.by_status[2],
              tally.by_status[3], tally.at_bound, degenerate_at_bound, tally.beyond_bound);
  EXPECT_EQ(tally.mismatched, 0);
  EXPECT_EQ(tally.beyond_bound, 0);
  // The sequences exercise every status (a test that never loses a track checks less).
  for (int s = 0; s < 4; ++s) EXPECT_GT(tally.by_status[s], 20) << "status " << s;
}

// The reference on its own: on textured frames with known sub-pixel motion its tracks follow the
// truth (docs/fixed-point.md §6 reports a median error of 0.0077 px for the target on such frames),
// so agreeing with the target also means agreeing with the motion.
TEST(IntTracker, FollowsKnownSubPixelMotion) {
  const int w = 128, h = 96, frames = 10;
  const double step_x = 0.37, step_y = -0.23;
  const std::vector<Frame> seq = textured_sequence(7, w, h, frames, step_x, step_y, {});
  IntTracker ref(int_tracker_default_config(w, h));
  ref.set_reference(seq[0].data());
  Points tracks;
  for (int y = 20; y <= h - 20; y += 8)
    for (int x = 20; x <= w - 20; x += 8) tracks.push_back({q16(x + 0.3), q16(y + 0.7)});
  const Points start = tracks;
  std::vector<double> errors;
  for (int t = 1; t < frames; ++t) {
    const std::vector<IntTracker::Result> r = ref.track(seq[t].data(), tracks);
    for (size_t i = 0; i < r.size(); ++i) {
      ASSERT_EQ(r[i].status, IntTracker::kOk) << "frame " << t << " point " << i;
      tracks[i] = {r[i].x_q16, r[i].y_q16};
      const double ex = r[i].x_q16 / 65536.0 - (start[i].first / 65536.0 + t * step_x);
      const double ey = r[i].y_q16 / 65536.0 - (start[i].second / 65536.0 + t * step_y);
      errors.push_back(std::hypot(ex, ey));
    }
  }
  std::sort(errors.begin(), errors.end());
  const double median = errors[errors.size() / 2], p90 = errors[errors.size() * 9 / 10];
  std::printf("known motion: %zu point-frames, median error %.4f px, p90 %.4f px\n", errors.size(), median, p90);
  EXPECT_LT(median, 0.05);
  EXPECT_LT(p90, 0.25);
}

TEST(IntTracker, EqualsTheTargetOnRecordedEpisodes) {
  Tally tally;
  for (const char* task : {"ring", "particle"}) {
    sim::EpisodeRequest req;
    req.task = task;
    data::Episode ep = sim::record_expert_episode(req);
    data::fill_projected_truth(ep);
    const auto& cam = ep.cameras[0];
    const int w = cam.width, h = cam.height, K = ep.num_keypoints();
    std::vector<Frame> frames;
    for (int t = 0; t < ep.num_steps(); ++t) {
      frames.push_back(rgb_to_gray_ref(ep.frame(0, t), w, h));
      Frame target_gray(static_cast<size_t>(w) * h);
      ASSERT_EQ(rgb_to_gray(ep.frame(0, t), w, h, 3 * w, target_gray.data(), w), kOk);
      ASSERT_EQ(frames.back(), target_gray) << task << " frame " << t;
    }
    Points tracks;
    const auto& truth = ep.camera_keypoints[0].truth;
    for (int k = 0; k < K; ++k)
      if (std::isfinite(truth(0, 2 * k)) && std::isfinite(truth(0, 2 * k + 1)))
        tracks.push_back({q16(truth(0, 2 * k)), q16(truth(0, 2 * k + 1))});
    // Extra tracks and per-frame probes over the whole scene (arm, objects, table, borders).
    const Points grid = point_grid(w, h, 8, 6, 6.0, 21);
    tracks.insert(tracks.end(), grid.begin(), grid.end());
    compare_sequence(task, int_tracker_default_config(w, h), frames, tracks, point_grid(w, h, 10, 8, 2.0, 22),
                     &tally);
    std::printf("%s: %d frames of %dx%d, %d keypoints\n", task, ep.num_steps(), w, h, K);
  }
  std::printf("recorded: %d comparisons, %d differ; reference statuses ok %d, out of image %d, low texture %d, "
              "high error %d\n",
              tally.compared, tally.mismatched, tally.by_status[0], tally.by_status[1], tally.by_status[2],
              tally.by_status[3]);
  EXPECT_EQ(tally.mismatched, 0);
  EXPECT_GT(tally.by_status[0], 1000);
}

}  // namespace
}  // namespace dpga::quant

namespace dpga::quant {
namespace {

// The template check (docs/fixed-point.md 6.1): patches and Q15 NCCs of the reference equal the
// target's on random images, points (inside, on and beyond the border, int32 extremes) and every
// side, and the NCC means what it says on constructed patches.
TEST(TemplateCheck, EqualsTheTargetAndMeansNcc) {
  constexpr int kW = 37, kH = 23;
  std::mt19937 rng(7);
  std::vector<uint8_t> a(kW * kH), b(kW * kH);
  int compared = 0, flats = 0, negatives = 0;
  for (int trial = 0; trial < 200; ++trial) {
    // Textured, low-contrast and flat images (a flat patch has NCC 0 by definition).
    const int mode = trial % 4, spread = mode == 0 ? 256 : mode == 1 ? 3 : mode == 2 ? 64 : 1;
    for (int i = 0; i < kW * kH; ++i) {
      a[i] = static_cast<uint8_t>(mode == 3 ? 200 : 100 + int(rng() % spread) - spread / 2 + (spread == 256 ? 28 : 0));
      b[i] = static_cast<uint8_t>(rng() % 256);
    }
    const int side = 3 + 2 * (trial % 7);
    const int32_t extremes[] = {INT32_MIN, -(40 << 16), -(1 << 15), 0, (1 << 15) - 1, 1 << 15, INT32_MAX};
    int32_t px = static_cast<int32_t>(rng() % ((kW + 10) << 16)) - (5 << 16);
    int32_t py = static_cast<int32_t>(rng() % ((kH + 10) << 16)) - (5 << 16);
    if (trial % 5 == 0) px = extremes[(trial / 5) % 7];
    if (trial % 7 == 0) py = extremes[(trial / 7) % 7];
    const std::vector<uint8_t> ra = template_patch_ref(a.data(), kW, kH, px, py, side);
    const std::vector<uint8_t> rb = template_patch_ref(b.data(), kW, kH, py, px, side);
    std::vector<uint8_t> ta(ra.size()), tb(rb.size());
    ASSERT_EQ(tracker_patch_u8(a.data(), kW, kH, kW, TrackPoint{px, py}, side, ta.data()), kOk);
    ASSERT_EQ(tracker_patch_u8(b.data(), kW, kH, kW, TrackPoint{py, px}, side, tb.data()), kOk);
    ASSERT_EQ(ra, ta) << "patch, trial " << trial;
    ASSERT_EQ(rb, tb) << "patch, trial " << trial;
    const int32_t ref = patch_ncc_q15_ref(ra, rb), tgt = tracker_patch_ncc_q15(ta.data(), tb.data(), side);
    ASSERT_EQ(ref, tgt) << "ncc, trial " << trial;
    EXPECT_GE(ref, -32768);
    EXPECT_LE(ref, 32768);
    flats += ref == 0 && mode == 3;
    negatives += ref < 0;
    ++compared;
  }
  EXPECT_EQ(compared, 200);
  EXPECT_EQ(flats, 50);   // every flat trial
  EXPECT_GT(negatives, 20);  // random pairs scatter around 0
  // Constructed: a patch with itself is 1, with its negative -1, with an affine copy 1; the
  // floor square roots may only raise |NCC| (then clamped), never lower it.
  std::vector<uint8_t> p(121), neg(121), aff(121);
  for (int i = 0; i < 121; ++i) {
    p[i] = static_cast<uint8_t>(rng() % 200);
    neg[i] = static_cast<uint8_t>(255 - p[i]);
    aff[i] = static_cast<uint8_t>(p[i] / 2 + 20);
  }
  EXPECT_EQ(patch_ncc_q15_ref(p, p), 32768);
  EXPECT_EQ(patch_ncc_q15_ref(p, neg), -32768);
  EXPECT_GE(patch_ncc_q15_ref(p, aff), 32700);  // p / 2 rounds down: nearly, not exactly, affine
  EXPECT_EQ(tracker_patch_ncc_q15(p.data(), neg.data(), 11), -32768);
  // Patch layout: row-major around the nearest pixel; (2.5, 1.5) px rounds to (3, 2).
  std::vector<uint8_t> ramp(kW * kH);
  for (int i = 0; i < kW * kH; ++i) ramp[i] = static_cast<uint8_t>(i % 251);
  const std::vector<uint8_t> q = template_patch_ref(ramp.data(), kW, kH, (5 << 16) / 2, (3 << 16) / 2, 3);
  const std::vector<uint8_t> want = {ramp[1 * kW + 2], ramp[1 * kW + 3], ramp[1 * kW + 4],
                                     ramp[2 * kW + 2], ramp[2 * kW + 3], ramp[2 * kW + 4],
                                     ramp[3 * kW + 2], ramp[3 * kW + 3], ramp[3 * kW + 4]};
  EXPECT_EQ(q, want);
  // Bad arguments.
  EXPECT_THROW(template_patch_ref(ramp.data(), kW, kH, 0, 0, 4), Error);
  EXPECT_THROW(template_patch_ref(ramp.data(), kW, kH, 0, 0, 17), Error);
  EXPECT_THROW(patch_ncc_q15_ref(p, std::vector<uint8_t>(9)), Error);
  std::vector<uint8_t> out(9);
  EXPECT_EQ(tracker_patch_u8(ramp.data(), kW, kH, kW, TrackPoint{0, 0}, 2, out.data()), kErrInvalidArgument);
  EXPECT_EQ(tracker_patch_u8(ramp.data(), kW, kH, kW - 1, TrackPoint{0, 0}, 3, out.data()), kErrInvalidArgument);
  EXPECT_EQ(tracker_patch_u8(nullptr, kW, kH, kW, TrackPoint{0, 0}, 3, out.data()), kErrNullPointer);
  EXPECT_EQ(tracker_patch_ncc_q15(p.data(), p.data(), 16), 0);
}

}  // namespace
}  // namespace dpga::quant
