#include "data/track_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

namespace dpga::data {

double percentile(std::vector<double> v, double pct) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(pct, 0.0, 100.0) / 100.0 * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

nlohmann::json TrackQuality::to_json() const {
  return {{"task", task},
          {"episodes", episodes},
          {"tracks", tracks},
          {"lost_tracks", lost_tracks},
          {"frames", frames},
          {"tracked_frames", tracked_frames},
          {"lost_frames", lost_frames},
          {"lost_fraction", lost_fraction()},
          {"reacquired_frames", reacquired_frames},
          {"reacquisitions", reacquisitions},
          {"reacquired_median_px", reacquired_median_px},
          {"reacquired_p95_px", reacquired_p95_px},
          {"reacquired_max_px", reacquired_max_px},
          {"median_px", median_px},
          {"p95_px", p95_px},
          {"mean_px", mean_px},
          {"max_px", max_px},
          {"drift_median_px", drift_median_px},
          {"drift_p95_px", drift_p95_px}};
}

void TrackReport::add(const Episode& ep) {
  const int T = ep.num_steps(), K = ep.num_keypoints();
  Samples& s = by_task_[ep.task];
  s.q.task = ep.task;
  bool counted = false;
  for (size_t c = 0; c < ep.camera_keypoints.size(); ++c) {
    const CameraKeypoints& ck = ep.camera_keypoints[c];
    if (!ck.has_annotation()) continue;
    if (!counted) {
      s.q.episodes++;
      counted = true;
    }
    for (int k = 0; k < K; ++k) {
      if (!ep.keypoints[k].dynamic) continue;
      if (ck.status[k] != uint8_t(KeypointStatus::kClicked)) continue;
      s.q.tracks++;
      const Eigen::Vector2d click(ck.annotated(0, 2 * k), ck.annotated(0, 2 * k + 1));
      const Eigen::Vector2d truth0(ck.truth(0, 2 * k), ck.truth(0, 2 * k + 1));
      bool lost = false;
      uint8_t before = ck.status[k];
      for (int t = 1; t < T; ++t) {
        const uint8_t st = ck.status[static_cast<size_t>(t) * K + k];
        const bool reacquired = st == uint8_t(KeypointStatus::kReacquired);
        if (reacquired && before == uint8_t(KeypointStatus::kLost)) s.q.reacquisitions++;
        before = st;
        s.q.frames++;
        if (st == uint8_t(KeypointStatus::kLost)) {
          s.q.lost_frames++;
          lost = true;
          continue;
        }
        if (st != uint8_t(KeypointStatus::kTracked) && !reacquired) continue;
        const Eigen::Vector2d p(ck.annotated(t, 2 * k), ck.annotated(t, 2 * k + 1));
        const Eigen::Vector2d truth(ck.truth(t, 2 * k), ck.truth(t, 2 * k + 1));
        if (!truth.allFinite()) continue;
        s.q.tracked_frames++;
        s.err.push_back((p - truth).norm());
        s.drift.push_back(((p - click) - (truth - truth0)).norm());
        if (reacquired) {
          s.q.reacquired_frames++;
          s.reacquired_err.push_back(s.err.back());
        }
      }
      if (lost) s.q.lost_tracks++;
    }
  }
}

TrackQuality TrackReport::summarize(const Samples& s) {
  TrackQuality q = s.q;
  if (!s.err.empty()) {
    q.median_px = percentile(s.err, 50);
    q.p95_px = percentile(s.err, 95);
    q.max_px = *std::max_element(s.err.begin(), s.err.end());
    q.mean_px = std::accumulate(s.err.begin(), s.err.end(), 0.0) / static_cast<double>(s.err.size());
    q.drift_median_px = percentile(s.drift, 50);
    q.drift_p95_px = percentile(s.drift, 95);
  }
  if (!s.reacquired_err.empty()) {
    q.reacquired_median_px = percentile(s.reacquired_err, 50);
    q.reacquired_p95_px = percentile(s.reacquired_err, 95);
    q.reacquired_max_px = *std::max_element(s.reacquired_err.begin(), s.reacquired_err.end());
  }
  return q;
}

std::vector<TrackQuality> TrackReport::per_task() const {
  std::vector<TrackQuality> out;
  for (const auto& [task, s] : by_task_) out.push_back(summarize(s));
  return out;
}

TrackQuality TrackReport::overall() const {
  Samples all;
  all.q.task = "all";
  for (const auto& [task, s] : by_task_) {
    all.err.insert(all.err.end(), s.err.begin(), s.err.end());
    all.drift.insert(all.drift.end(), s.drift.begin(), s.drift.end());
    all.reacquired_err.insert(all.reacquired_err.end(), s.reacquired_err.begin(), s.reacquired_err.end());
    all.q.reacquired_frames += s.q.reacquired_frames;
    all.q.reacquisitions += s.q.reacquisitions;
    all.q.episodes += s.q.episodes;
    all.q.frames += s.q.frames;
    all.q.tracked_frames += s.q.tracked_frames;
    all.q.lost_frames += s.q.lost_frames;
    all.q.lost_tracks += s.q.lost_tracks;
    all.q.tracks += s.q.tracks;
  }
  return summarize(all);
}

std::string format_track_table(const std::vector<TrackQuality>& rows, double max_median_px, double max_p95_px) {
  std::string out;
  char line[320];
  std::snprintf(line, sizeof line, "%-10s %4s %6s %6s %8s %7s %6s %7s %7s %9s %8s %8s %10s %9s %8s  %s\n", "task", "eps",
                "tracks", "lost", "tracked", "lost_fr", "lost%", "reacq", "reac_fr", "median_px", "p95_px", "max_px",
                "drift_med", "drift_p95", "reac_p95", "check");
  out += line;
  for (const TrackQuality& q : rows) {
    const char* verdict = q.tracked_frames == 0 ? "n/a" : q.meets(max_median_px, max_p95_px) ? "PASS" : "FAIL";
    std::snprintf(line, sizeof line, "%-10s %4d %6d %6d %8lld %7lld %6.1f %7d %7lld %9.3f %8.3f %8.3f %10.3f %9.3f %8.3f  %s\n",
                  q.task.c_str(), q.episodes, q.tracks, q.lost_tracks, static_cast<long long>(q.tracked_frames),
                  static_cast<long long>(q.lost_frames), 100.0 * q.lost_fraction(), q.reacquisitions,
                  static_cast<long long>(q.reacquired_frames), q.median_px, q.p95_px, q.max_px, q.drift_median_px,
                  q.drift_p95_px, q.reacquired_p95_px, verdict);
    out += line;
  }
  return out;
}

}  // namespace dpga::data
