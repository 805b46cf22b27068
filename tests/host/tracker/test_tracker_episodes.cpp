// The fixed-point tracker vs OpenCV on recorded episodes (`dpga record` HDF5 datasets): from
// each keypoint's projected truth in the first frame, both trackers follow it through every
// frame of camera 0; medians over all tracked (keypoint, frame) pairs must satisfy the same
// bounds as on the synthetic sequences: disagreement <= 0.25 px and error vs the projected
// truth no more than 0.2 px worse than OpenCV's. Also the host labeller's drift check and
// re-acquisition on a recorded particle demo.
// Episodes: the dataset at $DPGA_TRACKER_DATASET when set (any `dpga record` file), else one
// expert demonstration per task (ring, cable, particle; demo split, seed 0) recorded here with
// the simulator, so the comparison always runs on real recordings, in CI too.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "data/annotate.h"
#include "data/dataset.h"
#include "data/track_report.h"
#include "data/tracker.h"
#include "dpga/dpga.h"
#include "sim/record.h"

namespace {

std::vector<dpga::data::Episode> recorded_episodes() {
  if (const char* env = std::getenv("DPGA_TRACKER_DATASET")) return dpga::data::read_dataset(env);
  std::vector<dpga::data::Episode> eps;
  for (const char* task : {"ring", "cable", "particle"}) {
    dpga::sim::EpisodeRequest req;
    req.task = task;
    eps.push_back(dpga::sim::record_expert_episode(req));
    dpga::data::fill_projected_truth(eps.back());
  }
  return eps;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[v.size() / 2];
}

}  // namespace

TEST(TrackerEpisodes, AgreesWithOpenCVOnRecordedEpisodes) {
  const std::vector<dpga::data::Episode> episodes = recorded_episodes();
  ASSERT_FALSE(episodes.empty());
  std::vector<double> dis, err_fx, err_cv;
  int lost_fx = 0, lost_cv = 0, total = 0;
  int lost_by_status[4] = {0, 0, 0, 0};  // first loss of a track, by TrackStatus
  for (const auto& ep : episodes) {
    const auto& cam = ep.cameras[0];
    const int w = cam.width, h = cam.height, K = ep.num_keypoints();
    const auto& truth = ep.camera_keypoints[0].truth;
    dpga::TrackerConfig cfg = dpga::tracker_default_config(w, h);
    std::vector<uint8_t> state(dpga::tracker_state_size(cfg));
    dpga::Tracker tracker;
    ASSERT_EQ(dpga::tracker_init(&tracker, cfg, state.data(), state.size()), dpga::kOk);
    std::vector<uint8_t> gray(static_cast<size_t>(w) * h), prev_gray;
    ASSERT_EQ(dpga::rgb_to_gray(ep.frame(0, 0), w, h, 3 * w, gray.data(), w), dpga::kOk);
    ASSERT_EQ(dpga::tracker_set_reference(&tracker, gray.data(), w), dpga::kOk);
    std::vector<dpga::TrackPoint> fx(K);
    std::vector<cv::Point2f> cvp(K);
    std::vector<bool> alive_fx(K, true), alive_cv(K, true);
    for (int k = 0; k < K; ++k) {
      fx[k] = {static_cast<int32_t>(std::lround(truth(0, 2 * k) * 65536)),
               static_cast<int32_t>(std::lround(truth(0, 2 * k + 1) * 65536))};
      cvp[k] = cv::Point2f(static_cast<float>(truth(0, 2 * k)), static_cast<float>(truth(0, 2 * k + 1)));
    }
    for (int t = 1; t < ep.num_steps(); ++t) {
      prev_gray = gray;
      ASSERT_EQ(dpga::rgb_to_gray(ep.frame(0, t), w, h, 3 * w, gray.data(), w), dpga::kOk);
      std::vector<uint8_t> st(K);
      ASSERT_EQ(dpga::tracker_track(&tracker, gray.data(), w, fx.data(), fx.data(), st.data(), nullptr, K), dpga::kOk);
      std::vector<cv::Point2f> cvn;
      std::vector<uchar> cs;
      std::vector<float> ce;
      cv::calcOpticalFlowPyrLK(cv::Mat(h, w, CV_8U, prev_gray.data()), cv::Mat(h, w, CV_8U, gray.data()), cvp, cvn, cs,
                               ce, cv::Size(cfg.window, cfg.window), cfg.max_level,
                               cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01), 0, 1e-4);
      cvp = cvn;
      for (int k = 0; k < K; ++k) {
        const double tx = truth(t, 2 * k), ty = truth(t, 2 * k + 1);
        if (!(tx > 8 && tx < w - 8 && ty > 8 && ty < h - 8)) continue;
        ++total;
        if (alive_fx[k] && st[k] != dpga::kTrackOk && st[k] < 4) ++lost_by_status[st[k]];
        alive_fx[k] = alive_fx[k] && st[k] == dpga::kTrackOk;
        alive_cv[k] = alive_cv[k] && cs[k] != 0;
        lost_fx += !alive_fx[k];
        lost_cv += !alive_cv[k];
        if (!alive_fx[k] || !alive_cv[k]) continue;
        const double x = fx[k].x / 65536.0, y = fx[k].y / 65536.0;
        dis.push_back(std::hypot(x - cvp[k].x, y - cvp[k].y));
        err_fx.push_back(std::hypot(x - tx, y - ty));
        err_cv.push_back(std::hypot(cvp[k].x - tx, cvp[k].y - ty));
      }
    }
  }
  ASSERT_FALSE(dis.empty());
  std::printf("recorded episodes: %zu comparisons, median disagreement %.4f px, median error fixed %.4f px, "
              "OpenCV %.4f px; lost fixed %d, OpenCV %d of %d (tracks lost: out of image %d, low texture %d, "
              "high error %d)\n",
              dis.size(), median(dis), median(err_fx), median(err_cv), lost_fx, lost_cv, total, lost_by_status[1],
              lost_by_status[2], lost_by_status[3]);
  EXPECT_LE(median(dis), 0.25);
  EXPECT_LE(median(err_fx), median(err_cv) + 0.2);
}

// The host labelling tracker (data/tracker.h) on one recorded particle demo: the scoop tip is
// covered by particles while it is loaded, and frame-to-frame LK slides with them before the
// template check fires. The drift check must stop that, and re-acquisition must bring back
// frames without making the labels worse (docs/tracker.md).
TEST(TrackerEpisodes, LabellerDriftCheckAndReacquisitionOnAParticleDemo) {
  dpga::sim::EpisodeRequest req;
  req.task = "particle";
  dpga::data::Episode ep = dpga::sim::record_expert_episode(req);
  dpga::data::fill_projected_truth(ep);
  const dpga::data::FirstFrameClicks clicks = dpga::data::oracle_clicks(ep, 0, {});
  auto quality = [&](const dpga::data::TrackerParams& p) {
    dpga::data::Episode e = ep;
    dpga::data::annotate_camera(e, 0, clicks, p);
    dpga::data::TrackReport rep;
    rep.add(e);
    return rep.overall();
  };
  dpga::data::TrackerParams plain;  // session-1 defaults: no drift check, no re-acquisition
  plain.drift_radius = 0;
  plain.reacquire_ncc = 0;
  dpga::data::TrackerParams drift_only = plain;
  drift_only.drift_radius = dpga::data::TrackerParams{}.drift_radius;
  const dpga::data::TrackQuality q_plain = quality(plain), q_drift = quality(drift_only),
                                 q_full = quality(dpga::data::TrackerParams{});
  for (const auto* q : {&q_plain, &q_drift, &q_full})
    std::printf("particle demo: median %.2f p95 %.2f max %.2f px, %lld tracked (%lld re-acquired), %lld lost\n",
                q->median_px, q->p95_px, q->max_px, static_cast<long long>(q->tracked_frames),
                static_cast<long long>(q->reacquired_frames), static_cast<long long>(q->lost_frames));
  // Measured when written (expert particle demo, seed 0): plain max 5.0 px; drift check max
  // 2.2 px; with re-acquisition 63 -> 33 lost frames at max 2.7 px.
  EXPECT_GT(q_plain.max_px, 3.0) << "this demo no longer shows the drift the check is for";
  EXPECT_LE(q_drift.max_px, 3.0) << "the drift check let a sliding track through";
  EXPECT_LT(q_full.lost_frames, q_drift.lost_frames) << "re-acquisition brought nothing back";
  EXPECT_GT(q_full.reacquired_frames, 0);
  EXPECT_LE(q_full.p95_px, 3.0);
  EXPECT_LE(q_full.max_px, 3.0) << "a re-acquired label is off the keypoint";
}
