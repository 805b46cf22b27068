#pragma once
// Tracking quality of annotated episodes: per task, the dynamic keypoints' tracks against their
// projected truth (`dpga dataset track-report`, `dpga annotate` summary). Acceptance for ID demos
// at 128x96: median <= 1.0 px and p95 <= 3 px (issue 2).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "data/episode.h"

namespace dpga::data {

struct TrackQuality {
  std::string task;
  int episodes = 0;
  int64_t frames = 0;          // dynamic keypoint-frames after the first frame (all statuses)
  int64_t tracked_frames = 0;  // of those, kTracked or kReacquired with a finite truth: the error sample
  int64_t lost_frames = 0;     // kLost (left out of the error statistics, counted here)
  int64_t reacquired_frames = 0;  // kReacquired with a finite truth (part of tracked_frames)
  int reacquisitions = 0;      // lost -> re-acquired transitions
  int lost_tracks = 0;         // (episode, camera, keypoint) tracks that were lost at some frame
  int tracks = 0;              // dynamic (episode, camera, keypoint) tracks that were clicked
  // |track - truth| over tracked frames (kTracked and kReacquired) [px].
  double median_px = 0, p95_px = 0, max_px = 0, mean_px = 0;
  // The same over the re-acquired frames alone [px] (0 when there are none).
  double reacquired_median_px = 0, reacquired_p95_px = 0, reacquired_max_px = 0;
  // Lost fraction of the frames after the first.
  double lost_fraction() const { return frames > 0 ? static_cast<double>(lost_frames) / static_cast<double>(frames) : 0.0; }
  // Drift: |(track_t - click) - (truth_t - truth_0)| [px], the tracker's own error without
  // the click offset (equal to the error above when the clicks are noise-free).
  double drift_median_px = 0, drift_p95_px = 0;
  bool meets(double max_median_px, double max_p95_px) const {
    return tracked_frames > 0 && median_px <= max_median_px && p95_px <= max_p95_px;
  }
  nlohmann::json to_json() const;
};

// Accumulates episodes, then reports per task (sorted by task name) and over all.
class TrackReport {
 public:
  // Adds every annotated camera of the episode (episodes without annotation are skipped).
  void add(const Episode& ep);
  std::vector<TrackQuality> per_task() const;
  TrackQuality overall() const;

 private:
  struct Samples {
    std::vector<double> err, drift, reacquired_err;
    TrackQuality q;
  };
  static TrackQuality summarize(const Samples& s);
  std::map<std::string, Samples> by_task_;
};

// A fixed-width text table, one row per entry, with a PASS/FAIL column against the thresholds.
std::string format_track_table(const std::vector<TrackQuality>& rows, double max_median_px, double max_p95_px);

// Percentile (0..100) with linear interpolation between order statistics (numpy's default).
double percentile(std::vector<double> values, double pct);

}  // namespace dpga::data
