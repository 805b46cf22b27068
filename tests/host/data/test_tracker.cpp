







// LK keypoint tracker on synthetic sequences with known sub-pixel truth: accuracy, static
// keypoints, loss when the blob leaves the image or is occluded, and the forward-backward check.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "data/track_report.h"
#include "data/tracker.h"
#include "synthetic_episode.h"
#include "util/error.h"

using namespace dpga::data;

namespace {
constexpr uint8_t kTracked = uint8_t(KeypointStatus::kTracked);
constexpr uint8_t kLost = uint8_t(KeypointStatus::kLost);
constexpr uint8_t kStatic = uint8_t(KeypointStatus::kStatic);
constexpr uint8_t kClicked = uint8_t(KeypointStatus::kClicked);
constexpr uint8_t kMissing = uint8_t(KeypointStatus::kMissing);
constexpr uint8_t kReacquired = uint8_t(KeypointStatus::kReacquired);

FirstFrameClicks truth_clicks(const Episode& ep) {
  const RowMatrixXd& tr = ep.camera_keypoints[0].truth;
  return {Eigen::Vector2d(tr(0, 0), tr(0, 1)), Eigen::Vector2d(tr(0, 2), tr(0, 3))};
}

uint8_t status(const Episode& ep, int t, int k) { return ep.camera_keypoints[0].status[static_cast<size_t>(t) * 2 + k]; }

double error_at(const Episode& ep, int t, int k) {
  const CameraKeypoints& ck = ep.camera_keypoints[0];
  return std::hypot(ck.annotated(t, 2 * k) - ck.truth(t, 2 * k), ck.annotated(t, 2 * k + 1) - ck.truth(t, 2 * k + 1));
}
}  // namespace

TEST(Tracker, SubPixelAccuracyOnAMovingTexturedBlob) {
  synth::SyntheticOptions o;
  o.steps = 60;
  // Curved sub-pixel path: up to ~1.1 px per frame, never on the integer grid.
  o.path = [](int t) { return Eigen::Vector2d(30.37 + 0.9 * t + 2.0 * std::sin(0.15 * t), 40.61 + 0.45 * t); };
  Episode ep = synth::make_synthetic_episode(o);
  annotate_camera(ep, 0, truth_clicks(ep), TrackerParams{});
  EXPECT_EQ(status(ep, 0, 0), kClicked);
  TrackReport rep;
  rep.add(ep);
  TrackQuality q = rep.overall();
  std::printf("synthetic blob: median %.3f px, p95 %.3f px, max %.3f px over %lld frames, %lld lost\n", q.median_px,
              q.p95_px, q.max_px, static_cast<long long>(q.tracked_frames), static_cast<long long>(q.lost_frames));
  EXPECT_EQ(q.lost_frames, 0);
  EXPECT_EQ(q.tracked_frames, o.steps - 1);
  EXPECT_LT(q.median_px, 0.25);
  EXPECT_LT(q.p95_px, 0.5);
  for (int t = 1; t < o.steps; ++t) EXPECT_EQ(status(ep, t, 0), kTracked) << t;
}

TEST(Tracker, StaticKeypointStaysAtTheClick) {
  synth::SyntheticOptions o;
  o.steps = 10;
  Episode ep = synth::make_synthetic_episode(o);
  FirstFrameClicks clicks = truth_clicks(ep);
  clicks[1] = Eigen::Vector2d(99.6, 21.3);  // off the truth: a static keypoint keeps the click, not the truth
  annotate_camera(ep, 0, clicks, TrackerParams{});
  for (int t = 0; t < o.steps; ++t) {
    EXPECT_EQ(status(ep, t, 1), t == 0 ? kClicked : kStatic);
    EXPECT_EQ(ep.camera_keypoints[0].annotated(t, 2), 99.6);
    EXPECT_EQ(ep.camera_keypoints[0].annotated(t, 3), 21.3);
  }
}

TEST(Tracker, SkippedKeypointIsMissingEverywhere) {
  synth::SyntheticOptions o;
  o.steps = 5;
  Episode ep = synth::make_synthetic_episode(o);
  FirstFrameClicks clicks = truth_clicks(ep);
  clicks[0].reset();
  annotate_camera(ep, 0, clicks, TrackerParams{});
  for (int t = 0; t < o.steps; ++t) {
    EXPECT_EQ(status(ep, t, 0), kMissing);
    EXPECT_FALSE(ep.camera_keypoints[0].valid(t, 0, 2));
    EXPECT_EQ(ep.camera_keypoints[0].annotated(t, 0), 0.0);
  }
}

TEST(Tracker, LostWhenTheBlobLeavesTheImageAndStaysLost) {
  synth::SyntheticOptions o;
  o.steps = 40;
  // Moves right by 3 px a frame from x = 70: the centre leaves the 128-px image after step 19.
  o.path = [](int t) { return Eigen::Vector2d(70.3 + 3.0 * t, 50.2); };
  Episode ep = synth::make_synthetic_episode(o);
  annotate_camera(ep, 0, truth_clicks(ep), TrackerParams{});
  int first_lost = -1;
  for (int t = 1; t < o.steps; ++t)
    if (status(ep, t, 0) == kLost) {
      first_lost = t;
      break;
    }
  ASSERT_GT(first_lost, 0) << "the track must be flagged lost";
  EXPECT_LE(first_lost, 20) << "lost no later than the frame the centre leaves the image";
  EXPECT_GE(first_lost, 12) << "tracked while the blob is well inside";
  for (int t = 1; t < first_lost; ++t) EXPECT_LT(error_at(ep, t, 0), 1.0) << t;
  for (int t = first_lost; t < o.steps; ++t) EXPECT_EQ(status(ep, t, 0), kLost) << "no re-detection, t=" << t;
  EXPECT_EQ(status(ep, o.steps - 1, 1), kStatic);
  TrackReport rep;
  rep.add(ep);
  EXPECT_EQ(rep.overall().lost_frames, o.steps - first_lost);
  EXPECT_EQ(rep.overall().lost_tracks, 1);
}

TEST(Tracker, LostWhenOccluded) {
  synth::SyntheticOptions o;
  o.steps = 30;
  o.path = [](int t) { return Eigen::Vector2d(50.4 + 0.6 * t, 48.7); };
  // A flat grey slab drops over the blob at step 15.
  o.occlude_from = 15;
  o.occ_x0 = 40;
  o.occ_x1 = 90;
  o.occ_y0 = 30;
  o.occ_y1 = 70;
  Episode ep = synth::make_synthetic_episode(o);
  annotate_camera(ep, 0, truth_clicks(ep), TrackerParams{});
  for (int t = 1; t < 15; ++t) EXPECT_EQ(status(ep, t, 0), kTracked) << t;
  for (int t = 15; t < o.steps; ++t) EXPECT_EQ(status(ep, t, 0), kLost) << t;
}

TEST(Tracker, ForwardBackwardCheck) {
  synth::SyntheticOptions o;
  o.steps = 2;
  o.path = [](int t) { return Eigen::Vector2d(60.3 + 0.7 * t, 44.2 + 0.4 * t); };
  Episode ep = synth::make_synthetic_episode(o);
  const int W = o.width, H = o.height;
  const Eigen::Vector2d p0 = o.path(0);
  // Consistent motion: the backward track returns to the start.
  std::vector<TrackStep> s = track_points(ep.frame(0, 0), ep.frame(0, 1), W, H, {p0}, TrackerParams{});
  ASSERT_EQ(s.size(), 1u);
  EXPECT_TRUE(s[0].ok);
  EXPECT_LT(s[0].fb_error, 0.1);
  EXPECT_LT((s[0].pos - o.path(1)).norm(), 0.2);
  // Next frame = unrelated noise: whatever LK converges to, it does not come back.
  std::vector<uint8_t> noise(static_cast<size_t>(W) * H * 3);
  uint32_t x = 12345;
  for (uint8_t& b : noise) b = static_cast<uint8_t>((x = x * 1664525u + 1013904223u) >> 24);
  TrackerParams strict;
  s = track_points(ep.frame(0, 0), noise.data(), W, H, {p0}, strict);
  EXPECT_FALSE(s[0].ok) << "fb error " << s[0].fb_error;
  // The same pair with the check effectively off shows the threshold is what rejects it when
  // LK itself reports success.
  TrackerParams lax;
  lax.fb_threshold = 1e9;
  lax.min_eig = 0;
  std::vector<TrackStep> l = track_points(ep.frame(0, 0), noise.data(), W, H, {p0}, lax);
  if (l[0].ok) EXPECT_GT(l[0].fb_error, strict.fb_threshold);
  // A threshold between the consistent track's error and the inconsistent one separates them.
  TrackerParams tight;
  tight.fb_threshold = 1e-6;
  s = track_points(ep.frame(0, 0), ep.frame(0, 1), W, H, {p0}, tight);
  EXPECT_FALSE(s[0].ok) << "an (almost) zero threshold rejects even a good track";
}

TEST(Tracker, TemplateNccFlagsAChangedAppearance) {
  // The blob's texture turns 4 degrees a frame about its (fixed) centre: frame-to-frame LK
  // follows it, but after ~45 degrees the patch no longer resembles the clicked one.
  synth::SyntheticOptions o;
  o.steps = 40;
  o.path = [](int) { return Eigen::Vector2d(60.3, 45.6); };
  o.blob_rotation_per_step = 4.0 * M_PI / 180.0;
  Episode ep = synth::make_synthetic_episode(o);
  TrackerParams off;
  off.min_template_ncc = 0;
  off.drift_radius = 0;  // the drift check (frame-0 template too) would also catch the turn
  annotate_camera(ep, 0, truth_clicks(ep), off);
  for (int t = 1; t < o.steps; ++t) EXPECT_EQ(status(ep, t, 0), kTracked) << "without the check, t=" << t;
  TrackerParams on = off;
  on.min_template_ncc = 0.5;
  annotate_camera(ep, 0, truth_clicks(ep), on);
  int first_lost = -1;
  for (int t = 1; t < o.steps && first_lost < 0; ++t)
    if (status(ep, t, 0) == kLost) first_lost = t;
  EXPECT_GT(first_lost, 3) << "small rotations keep the track";
  EXPECT_LT(first_lost, 30) << "a 120 degree turn must fail the NCC check";
}

TEST(Tracker, StepNccToleratesGradualChangeButNotAJump) {
  // Gradual: the texture turns 4 degrees a frame (as an object tilting with the gripper). The
  // frame-to-frame check keeps the whole track, where the frame-0 template check drops it.
  synth::SyntheticOptions o;
  o.steps = 40;
  o.path = [](int) { return Eigen::Vector2d(60.3, 45.6); };
  o.blob_rotation_per_step = 4.0 * M_PI / 180.0;
  Episode ep = synth::make_synthetic_episode(o);
  TrackerParams step_only;
  step_only.min_template_ncc = 0;
  step_only.drift_radius = 0;
  step_only.min_step_ncc = 0.7;
  annotate_camera(ep, 0, truth_clicks(ep), step_only);
  for (int t = 1; t < o.steps; ++t) EXPECT_EQ(status(ep, t, 0), kTracked) << "gradual change, t=" << t;
  // A jump: the texture turns 45 degrees between frames. With the other checks off, only the
  // step check flags it.
  o.steps = 3;
  o.blob_rotation_per_step = M_PI / 4;
  Episode jump = synth::make_synthetic_episode(o);
  TrackerParams lax;
  lax.fb_threshold = 1e9;
  lax.min_eig = 0;
  lax.min_template_ncc = 0;
  lax.drift_radius = 0;
  lax.reacquire_ncc = 0;
  annotate_camera(jump, 0, truth_clicks(jump), lax);
  EXPECT_EQ(status(jump, 1, 0), kTracked) << "without the step check LK keeps the point";
  lax.min_step_ncc = 0.7;
  annotate_camera(jump, 0, truth_clicks(jump), lax);
  EXPECT_EQ(status(jump, 1, 0), kLost);
  EXPECT_EQ(status(jump, 2, 0), kLost);
}

TEST(Tracker, AnchorCorrectionDoesNotHurtARigidTrack) {
  synth::SyntheticOptions o;
  o.steps = 50;
  o.path = [](int t) { return Eigen::Vector2d(30.37 + 0.9 * t, 40.61 + 0.45 * t); };
  Episode ep = synth::make_synthetic_episode(o);
  TrackReport plain, anchored;
  annotate_camera(ep, 0, truth_clicks(ep), TrackerParams{});
  plain.add(ep);
  TrackerParams p;
  p.anchor_jump = 1.0;
  annotate_camera(ep, 0, truth_clicks(ep), p);
  anchored.add(ep);
  EXPECT_EQ(anchored.overall().lost_frames, 0);
  EXPECT_LE(anchored.overall().p95_px, plain.overall().p95_px + 0.02);
  EXPECT_LT(anchored.overall().median_px, 0.25);
}

namespace {
// The blob slides under a flat slab for frames [from, until) and is visible again afterwards
// (the slab is gone): spliced from the same sequence with and without the slab.
Episode occluded_for_a_while(synth::SyntheticOptions o, int from, int until) {
  const Episode visible = synth::make_synthetic_episode(o);
  o.occlude_from = from;
  Episode ep = synth::make_synthetic_episode(o);
  const size_t frame_bytes = static_cast<size_t>(o.width) * o.height * 3;
  std::copy(visible.rgb[0].begin() + static_cast<std::ptrdiff_t>(until * frame_bytes), visible.rgb[0].end(),
            ep.rgb[0].begin() + static_cast<std::ptrdiff_t>(until * frame_bytes));
  return ep;
}

// Re-acquisition on with a 12 px search radius, whatever the defaults.
TrackerParams with_reacquisition() {
  TrackerParams p;
  p.reacquire_ncc = 0.8;
  p.reacquire_radius = 12;
  return p;
}

TrackerParams without_reacquisition() {
  TrackerParams p;
  p.reacquire_ncc = 0;
  return p;
}

int first_with_status(const Episode& ep, uint8_t st, int from = 1) {
  for (int t = from; t < ep.num_steps(); ++t)
    if (status(ep, t, 0) == st) return t;
  return -1;
}

synth::SyntheticOptions slab_over_the_blob() {
  synth::SyntheticOptions o;
  o.steps = 40;
  // ~1.8 px of motion during the five covered frames.
  o.path = [](int t) { return Eigen::Vector2d(50.4 + 0.36 * t, 48.7 + 0.05 * t); };
  o.occ_x0 = 35;
  o.occ_x1 = 85;
  o.occ_y0 = 30;
  o.occ_y1 = 70;
  return o;
}
}  // namespace

TEST(Tracker, ReacquiresTheBlobWhereItReappears) {
  // The blob's texture repeats every ~6.4 px: a search that trusts the first good match (or LK
  // from the template started at the last position) can lock one period off.
  const synth::SyntheticOptions o = slab_over_the_blob();
  const Episode base = occluded_for_a_while(o, 15, 20);
  Episode off = base;
  annotate_camera(off, 0, truth_clicks(off), without_reacquisition());
  for (int t = 15; t < o.steps; ++t) EXPECT_EQ(status(off, t, 0), kLost) << "re-acquisition off, t=" << t;
  Episode ep = base;
  annotate_camera(ep, 0, truth_clicks(ep), with_reacquisition());
  for (int t = 1; t < 15; ++t) EXPECT_EQ(status(ep, t, 0), kTracked) << t;
  for (int t = 15; t < 20; ++t) EXPECT_EQ(status(ep, t, 0), kLost) << "covered, t=" << t;
  EXPECT_EQ(first_with_status(ep, kReacquired), 20) << "re-acquired as soon as it reappears";
  for (int t = 20; t < o.steps; ++t) {
    EXPECT_EQ(status(ep, t, 0), kReacquired) << t;
    EXPECT_LT(error_at(ep, t, 0), 0.3) << "re-acquired track off the truth, t=" << t;
  }
  TrackReport rep;
  rep.add(ep);
  const TrackQuality q = rep.overall();
  EXPECT_EQ(q.lost_frames, 5);
  EXPECT_EQ(q.reacquired_frames, o.steps - 20);
  EXPECT_EQ(q.reacquisitions, 1);
  EXPECT_EQ(q.tracked_frames, o.steps - 1 - 5);  // tracked + re-acquired
}

TEST(Tracker, ReacquisitionRejectsALookAlike) {
  // A twin of the blob (its disc copied 21 px to the left) appears while the blob is covered:
  // two equal matches within the search radius, so the keypoint stays lost rather than risk
  // the wrong one.
  const synth::SyntheticOptions o = slab_over_the_blob();
  TrackerParams wide = with_reacquisition();
  wide.reacquire_radius = 24;  // the twin (~18 px from the last position) is inside the search
  Episode ep = occluded_for_a_while(o, 15, 20);
  const int W = o.width;
  const size_t frame_bytes = static_cast<size_t>(W) * o.height * 3;
  for (int t = 20; t < o.steps; ++t) {
    uint8_t* img = ep.rgb[0].data() + t * frame_bytes;
    const std::vector<uint8_t> pristine(img, img + frame_bytes);
    const Eigen::Vector2d c = o.path(t);
    for (int y = 0; y < o.height; ++y)
      for (int x = 0; x + 21 < W; ++x)
        if (std::hypot(x + 21 - c.x(), y - c.y()) <= o.radius + 1.5)
          for (int ch = 0; ch < 3; ++ch)
            img[(static_cast<size_t>(y) * W + x) * 3 + ch] = pristine[(static_cast<size_t>(y) * W + x + 21) * 3 + ch];
  }
  annotate_camera(ep, 0, truth_clicks(ep), wide);
  ASSERT_EQ(status(ep, 15, 0), kLost);
  for (int t = 15; t < o.steps; ++t) EXPECT_EQ(status(ep, t, 0), kLost) << "ambiguous, t=" << t;
  // The margin is what rejects it: without it one of the twins is taken.
  TrackerParams no_margin = wide;
  no_margin.reacquire_margin = 0;
  annotate_camera(ep, 0, truth_clicks(ep), no_margin);
  EXPECT_GT(first_with_status(ep, kReacquired), 0);
  // Without the twin the same blob is re-acquired, at the right place.
  Episode clean = occluded_for_a_while(o, 15, 20);
  annotate_camera(clean, 0, truth_clicks(clean), wide);
  EXPECT_EQ(first_with_status(clean, kReacquired), 20);
  EXPECT_LT(error_at(clean, 20, 0), 0.3);
}

TEST(Tracker, ReacquisitionOnlyNearTheLastPosition) {
  // While covered, the blob jumps 25 px (beyond the 12 px search radius): it stays lost; with
  // a larger radius it is found again.
  synth::SyntheticOptions o = slab_over_the_blob();
  o.path = [](int t) { return Eigen::Vector2d(t < 17 ? 50.4 + 0.3 * t : 75.4 + 0.3 * t, 48.7); };
  o.occ_x1 = 100;
  Episode ep = occluded_for_a_while(o, 15, 20);
  annotate_camera(ep, 0, truth_clicks(ep), with_reacquisition());
  for (int t = 15; t < o.steps; ++t) EXPECT_EQ(status(ep, t, 0), kLost) << t;
  TrackerParams wide = with_reacquisition();
  wide.reacquire_radius = 32;
  annotate_camera(ep, 0, truth_clicks(ep), wide);
  const int back = first_with_status(ep, kReacquired);
  EXPECT_EQ(back, 20);
  for (int t = std::max(back, 1); t < o.steps; ++t) EXPECT_LT(error_at(ep, t, 0), 0.3) << t;
}

TEST(Tracker, ReacquisitionDoesNotLockOntoTheOccluderOrBackground) {
  // Covered for good (LostWhenOccluded), and the blob leaving the image: nothing to find.
  synth::SyntheticOptions o = slab_over_the_blob();
  o.occlude_from = 15;
  Episode covered = synth::make_synthetic_episode(o);
  annotate_camera(covered, 0, truth_clicks(covered), with_reacquisition());
  for (int t = 15; t < o.steps; ++t) EXPECT_EQ(status(covered, t, 0), kLost) << t;
  synth::SyntheticOptions gone;
  gone.steps = 40;
  gone.path = [](int t) { return Eigen::Vector2d(70.3 + 3.0 * t, 50.2); };
  Episode left = synth::make_synthetic_episode(gone);
  annotate_camera(left, 0, truth_clicks(left), with_reacquisition());
  const int lost_at = first_with_status(left, kLost);
  ASSERT_GT(lost_at, 0);
  for (int t = lost_at; t < gone.steps; ++t) EXPECT_EQ(status(left, t, 0), kLost) << t;
}

TEST(Tracker, RejectsBadParametersAndClicks) {
  synth::SyntheticOptions o;
  o.steps = 3;
  Episode ep = synth::make_synthetic_episode(o);
  TrackerParams p;
  p.window = 14;
  EXPECT_THROW(annotate_camera(ep, 0, truth_clicks(ep), p), dpga::Error);
  p = TrackerParams{};
  p.levels = -1;
  EXPECT_THROW(annotate_camera(ep, 0, truth_clicks(ep), p), dpga::Error);
  p = TrackerParams{};
  p.min_step_ncc = 1.5;
  EXPECT_THROW(annotate_camera(ep, 0, truth_clicks(ep), p), dpga::Error);
  p = TrackerParams{};
  p.reacquire_ncc = 1.2;
  EXPECT_THROW(annotate_camera(ep, 0, truth_clicks(ep), p), dpga::Error);
  p = TrackerParams{};
  p.reacquire_radius = 0.5;
  EXPECT_THROW(annotate_camera(ep, 0, truth_clicks(ep), p), dpga::Error);
  FirstFrameClicks outside = {Eigen::Vector2d(130.0, 5.0), std::nullopt};
  EXPECT_THROW(annotate_camera(ep, 0, outside, TrackerParams{}), dpga::Error);
  EXPECT_THROW(annotate_camera(ep, 0, {std::nullopt}, TrackerParams{}), dpga::Error);  // wrong count
  EXPECT_THROW(annotate_camera(ep, 1, truth_clicks(ep), TrackerParams{}), dpga::Error);
}

TEST(TrackReport, PercentileMatchesNumpy) {
  // numpy.percentile([1, 2, 3, 4, 10], [50, 95]) = [3.0, 8.8]
  EXPECT_DOUBLE_EQ(percentile({10, 1, 3, 2, 4}, 50), 3.0);
  EXPECT_NEAR(percentile({10, 1, 3, 2, 4}, 95), 8.8, 1e-12);
  EXPECT_DOUBLE_EQ(percentile({7}, 95), 7.0);
  EXPECT_DOUBLE_EQ(percentile({}, 50), 0.0);
}

TEST(TrackReport, CountsAndErrorsOfAHandMadeTrack) {
  synth::SyntheticOptions o;
  o.steps = 6;
  Episode ep = synth::make_synthetic_episode(o);
  CameraKeypoints& ck = ep.camera_keypoints[0];
  ck.annotated = ck.truth;
  ck.status.assign(12, kStatic);
  // Dynamic keypoint: clicked 0.5 px right of the truth, then errors 0.5, 1.5, 2.5 px, then lost twice.
  const uint8_t st[6] = {kClicked, kTracked, kTracked, kTracked, kLost, kLost};
  const double dx[6] = {0.5, 0.5, 1.5, 2.5, 9, 9};
  for (int t = 0; t < 6; ++t) {
    ck.status[2 * t] = st[t];
    ck.annotated(t, 0) += dx[t];
  }
  ck.status[1] = kClicked;
  TrackReport rep;
  rep.add(ep);
  ep.task = "cable";
  rep.add(ep);
  std::vector<TrackQuality> tasks = rep.per_task();
  ASSERT_EQ(tasks.size(), 2u);
  EXPECT_EQ(tasks[0].task, "cable");
  const TrackQuality& q = tasks[1];
  EXPECT_EQ(q.task, "ring");
  EXPECT_EQ(q.episodes, 1);
  EXPECT_EQ(q.tracks, 1);
  EXPECT_EQ(q.frames, 5);
  EXPECT_EQ(q.tracked_frames, 3);
  EXPECT_EQ(q.lost_frames, 2);
  EXPECT_EQ(q.lost_tracks, 1);
  EXPECT_NEAR(q.median_px, 1.5, 1e-9);
  EXPECT_NEAR(q.max_px, 2.5, 1e-9);
  EXPECT_NEAR(q.drift_median_px, 1.0, 1e-9);  // errors minus the 0.5 px click offset
  EXPECT_TRUE(q.meets(1.5, 3.0));
  EXPECT_FALSE(q.meets(1.0, 3.0));
  EXPECT_EQ(rep.overall().tracked_frames, 6);
}

TEST(TrackReport, ReacquiredFramesAreCountedAndInTheErrorSample) {
  synth::SyntheticOptions o;
  o.steps = 8;
  Episode ep = synth::make_synthetic_episode(o);
  CameraKeypoints& ck = ep.camera_keypoints[0];
  ck.annotated = ck.truth;
  ck.status.assign(16, kStatic);
  // Two losses, each followed by a re-acquisition; errors 0.1 (tracked), 1, 2, 3 (re-acquired).
  const uint8_t st[8] = {kClicked, kTracked, kLost, kReacquired, kReacquired, kLost, kLost, kReacquired};
  const double dx[8] = {0, 0.1, 9, 1, 2, 9, 9, 3};
  for (int t = 0; t < 8; ++t) {
    ck.status[2 * t] = st[t];
    ck.annotated(t, 0) += dx[t];
  }
  ck.status[1] = kClicked;
  TrackReport rep;
  rep.add(ep);
  const TrackQuality q = rep.overall();
  EXPECT_EQ(q.frames, 7);
  EXPECT_EQ(q.lost_frames, 3);
  EXPECT_NEAR(q.lost_fraction(), 3.0 / 7.0, 1e-12);
  EXPECT_EQ(q.tracked_frames, 4);
  EXPECT_EQ(q.reacquired_frames, 3);
  EXPECT_EQ(q.reacquisitions, 2);
  EXPECT_EQ(q.lost_tracks, 1);
  EXPECT_NEAR(q.max_px, 3.0, 1e-9);
  EXPECT_NEAR(q.median_px, 1.5, 1e-9);
  EXPECT_NEAR(q.reacquired_median_px, 2.0, 1e-9);
  EXPECT_NEAR(q.reacquired_max_px, 3.0, 1e-9);
  EXPECT_TRUE(ck.valid(3, 0, 2)) << "a re-acquired label is used for training";
  EXPECT_FALSE(ck.valid(2, 0, 2));
}
