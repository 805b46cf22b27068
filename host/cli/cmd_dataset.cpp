// `dpga dataset ...`: look at HDF5 datasets.
//   info FILE [--json]                  layout summary (validates every episode's shapes)
//   track-report FILE [--json]          dynamic keypoint track vs projected truth, per task
//   video FILE --out DIR                one video per episode and camera, keypoints drawn
//   frame FILE --out PNG                one frame as PNG
#include <cstdio>
#include <filesystem>
#include <map>

#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "data/annotate.h"
#include "data/dataset.h"
#include "data/image_io.h"
#include "data/track_report.h"
#include "data/tracker.h"
#include "data/video.h"
#include "util/error.h"
#include "util/progress.h"

namespace dpga::cli {
namespace {
namespace fs = std::filesystem;

// ------------------------------------------------------------------ info

struct InfoArgs {
  std::string file;
  bool json = false;
} info_args;

void run_info() {
  const data::DatasetInfo info = data::read_dataset_info(info_args.file);
  std::map<std::string, std::pair<int, int>> per;  // "task/condition" -> (episodes, successes)
  for (int i = 0; i < info.num_episodes; ++i) {
    auto& p = per[info.tasks[i] + "/" + info.conditions[i]];
    p.first++;
    p.second += info.success[i];
  }
  int annotated = 0;
  for (uint8_t a : info.episode_annotated) annotated += a;
  const uintmax_t bytes = fs::file_size(info_args.file);
  if (info_args.json) {
    nlohmann::json j = {{"file", info_args.file},
                        {"format_version", info.format_version},
                        {"task", info.task},
                        {"episodes", info.num_episodes},
                        {"steps", info.num_steps},
                        {"total_steps", info.total_steps()},
                        {"annotated", info.annotated},
                        {"annotated_episodes", annotated},
                        {"file_bytes", bytes},
                        {"cameras", nlohmann::json::array()},
                        {"keypoints", nlohmann::json::array()},
                        {"groups", nlohmann::json::array()}};
    for (size_t c = 0; c < info.camera_names.size(); ++c)
      j["cameras"].push_back({{"name", info.camera_names[c]},
                              {"width", info.camera_sizes[c].first},
                              {"height", info.camera_sizes[c].second}});
    for (const data::KeypointInfo& k : info.keypoints) j["keypoints"].push_back({{"name", k.name}, {"dynamic", k.dynamic}});
    for (const auto& [key, v] : per)
      j["groups"].push_back({{"task_condition", key}, {"episodes", v.first}, {"successes", v.second}});
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("%s: dpga dataset v%d, %.1f MiB\n", info_args.file.c_str(), info.format_version, bytes / 1048576.0);
  std::printf("  task %s, %d episodes, %lld steps, annotated %d/%d\n", info.task.c_str(), info.num_episodes,
              static_cast<long long>(info.total_steps()), annotated, info.num_episodes);
  for (size_t c = 0; c < info.camera_names.size(); ++c)
    std::printf("  camera %s %dx%d\n", info.camera_names[c].c_str(), info.camera_sizes[c].first,
                info.camera_sizes[c].second);
  for (const data::KeypointInfo& k : info.keypoints)
    std::printf("  keypoint %s (%s)\n", k.name.c_str(), k.dynamic ? "dynamic" : "static");
  for (const auto& [key, v] : per) std::printf("  %-24s %3d episodes, %3d successes\n", key.c_str(), v.first, v.second);
}

// ------------------------------------------------------------------ track-report

struct ReportArgs {
  std::string file, condition;
  bool json = false, retrack = false, check = false;
  double max_median = 1.0, max_p95 = 3.0;
  data::OracleClickOptions click;
  data::TrackerParams tracker;
} report_args;

void run_track_report() {
  using namespace dpga::data;
  ReportArgs& a = report_args;
  const DatasetInfo info = read_dataset_info(a.file);
  require(info.num_episodes > 0, "'" + a.file + "' has no episodes");
  if (!a.retrack)
    require(info.annotated, "'" + a.file + "' is not annotated (run dpga annotate, or pass --retrack)");
  validate_tracker_params(a.tracker);
  TrackReport report;
  int used = 0;
  Progress progress("track-report", info.num_episodes);
  for (int i = 0; i < info.num_episodes; ++i) {
    progress.update(i);
    if (!a.condition.empty() && info.conditions[i] != a.condition) continue;
    Episode ep = read_episode(a.file, i);
    if (a.retrack)
      for (int c = 0; c < static_cast<int>(ep.cameras.size()); ++c)
        annotate_camera(ep, c, oracle_clicks(ep, c, a.click), a.tracker);
    report.add(ep);
    ++used;
  }
  progress.finish();
  require(used > 0, "no episode of '" + a.file + "' has condition '" + a.condition + "'");
  std::vector<TrackQuality> rows = report.per_task();
  bool pass = true;
  for (const TrackQuality& q : rows) pass = pass && q.meets(a.max_median, a.max_p95);
  if (a.json) {
    nlohmann::json j = {{"file", a.file},
                        {"condition", a.condition.empty() ? "all" : a.condition},
                        {"episodes", used},
                        {"retracked", a.retrack},
                        {"max_median_px", a.max_median},
                        {"max_p95_px", a.max_p95},
                        {"pass", pass},
                        {"per_task", nlohmann::json::array()},
                        {"overall", report.overall().to_json()}};
    if (a.retrack)
      j["tracker"] = {{"window", a.tracker.window},       {"levels", a.tracker.levels},
                      {"fb_threshold_px", a.tracker.fb_threshold}, {"min_eig", a.tracker.min_eig},
                      {"color", a.tracker.color},         {"click_noise_px", a.click.noise_px},
                      {"min_template_ncc", a.tracker.min_template_ncc}, {"min_step_ncc", a.tracker.min_step_ncc}, {"anchor_jump_px", a.tracker.anchor_jump},
                      {"drift_radius_px", a.tracker.drift_radius}, {"max_drift_px", a.tracker.max_drift},
                      {"reacquire_ncc", a.tracker.reacquire_ncc}, {"reacquire_radius_px", a.tracker.reacquire_radius},
                      {"reacquire_window", a.tracker.reacquire_window}, {"reacquire_margin", a.tracker.reacquire_margin}};
    for (const TrackQuality& q : rows) j["per_task"].push_back(q.to_json());
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%s: %d episodes%s%s, dynamic keypoint track vs projected truth (accept: median <= %.2f px, p95 <= %.2f px)\n",
                a.file.c_str(), used, a.condition.empty() ? "" : (" (" + a.condition + ")").c_str(),
                a.retrack ? ", re-tracked from oracle clicks" : "", a.max_median, a.max_p95);
    rows.push_back(report.overall());
    std::printf("%s", format_track_table(rows, a.max_median, a.max_p95).c_str());
  }
  if (a.check && !pass) throw Error("tracking quality below the acceptance thresholds");
}

// ------------------------------------------------------------------ video / frame

struct VideoArgs {
  std::string file, out, camera, format = "avi";
  int episode = -1, fps = 10;
} video_args;

int camera_index(const data::Episode& ep, const std::string& name) {
  if (name.empty()) return 0;
  for (size_t c = 0; c < ep.cameras.size(); ++c)
    if (ep.cameras[c].name == name) return static_cast<int>(c);
  throw Error("the episode has no camera '" + name + "'");
}

void run_video() {
  VideoArgs& a = video_args;
  require(a.format == "avi" || a.format == "mp4", "--format must be avi or mp4");
  std::error_code ec;
  require(fs::is_directory(a.out, ec), "--out '" + a.out + "' is not a directory");
  const data::DatasetInfo info = data::read_dataset_info(a.file);
  require(!info.camera_names.empty(), "'" + a.file + "' has no camera frames");
  std::vector<int> eps;
  if (a.episode >= 0) {
    require(a.episode < info.num_episodes, "episode " + std::to_string(a.episode) + " out of range (the dataset has " +
                                               std::to_string(info.num_episodes) + ")");
    eps.push_back(a.episode);
  } else {
    for (int i = 0; i < info.num_episodes; ++i) eps.push_back(i);
  }
  Progress progress("video", static_cast<int64_t>(eps.size()));
  int videos = 0, done = 0;
  for (int i : eps) {
    data::Episode ep = data::read_episode(a.file, i);
    std::vector<int> cams;
    if (a.camera.empty())
      for (int c = 0; c < static_cast<int>(ep.cameras.size()); ++c) cams.push_back(c);
    else
      cams.push_back(camera_index(ep, a.camera));
    for (int c : cams) {
      char name[128];
      std::snprintf(name, sizeof name, "%s_%s_ep%03d_%s.%s", ep.task.c_str(), ep.condition.c_str(), i,
                    ep.cameras[c].name.c_str(), a.format.c_str());
      data::write_episode_video(ep, c, (fs::path(a.out) / name).string(), a.fps);
      ++videos;
    }
    progress.update(++done);
  }
  progress.finish();
  std::printf("wrote %d videos (%zu episodes) to %s\n", videos, eps.size(), a.out.c_str());
}

struct FrameArgs {
  std::string file, out, camera;
  int episode = 0, t = 0;
} frame_args;

void run_frame() {
  FrameArgs& a = frame_args;
  data::Episode ep = data::read_episode(a.file, a.episode);
  const int c = camera_index(ep, a.camera);
  require(c < static_cast<int>(ep.cameras.size()), "'" + a.file + "' has no camera frames");
  require(a.t >= 0 && a.t < ep.num_steps(),
          "--t " + std::to_string(a.t) + " out of range (the episode has " + std::to_string(ep.num_steps()) + " frames)");
  data::save_png(a.out, ep.frame(c, a.t), ep.cameras[c].width, ep.cameras[c].height);
  std::printf("wrote %s\n", a.out.c_str());
}

Command dataset_command(
    "dataset", "inspect HDF5 datasets: info, track-report, video, frame", [](CLI::App& app) {
      app.require_subcommand(1);
      CLI::App* info = app.add_subcommand("info", "summary of a dataset (validates its layout)");
      info->add_option("file", info_args.file, "HDF5 dataset")->required();
      add_json_flag(*info, info_args.json);
      info->callback(run_info);

      CLI::App* rep = app.add_subcommand("track-report", "dynamic keypoint tracks vs projected truth, per task");
      ReportArgs& r = report_args;
      rep->add_option("file", r.file, "annotated HDF5 dataset")->required();
      rep->add_option("--condition", r.condition, "only episodes of this condition (e.g. id)");
      rep->add_flag("--retrack", r.retrack, "re-track from oracle clicks in memory (to tune LK; nothing written)");
      rep->add_option("--click-noise", r.click.noise_px, "with --retrack: oracle click noise [px]")->capture_default_str();
      rep->add_option("--seed", r.click.seed, "with --retrack: click noise seed")->capture_default_str();
      rep->add_option("--window", r.tracker.window, "with --retrack: LK window [px]")->capture_default_str();
      rep->add_option("--levels", r.tracker.levels, "with --retrack: LK pyramid levels")->capture_default_str();
      rep->add_option("--iterations", r.tracker.max_iterations, "with --retrack: LK iterations")->capture_default_str();
      rep->add_option("--fb-threshold", r.tracker.fb_threshold, "with --retrack: forward-backward threshold [px]")
          ->capture_default_str();
      rep->add_option("--min-eig", r.tracker.min_eig, "with --retrack: LK min eigenvalue")->capture_default_str();
      rep->add_option("--border", r.tracker.border, "with --retrack: border margin [px]")->capture_default_str();
      rep->add_option("--color", r.tracker.color, "with --retrack: track on RGB (1) or grey (0)")->capture_default_str();
      rep->add_option("--min-ncc", r.tracker.min_template_ncc, "with --retrack: occlusion check NCC, 0 = off")
          ->capture_default_str();
      rep->add_option("--min-step-ncc", r.tracker.min_step_ncc, "with --retrack: frame-to-frame NCC check, 0 = off")
          ->capture_default_str();
      rep->add_option("--anchor-jump", r.tracker.anchor_jump, "with --retrack: frame-0 drift correction limit [px], 0 = off")
          ->capture_default_str();
      rep->add_option("--drift-radius", r.tracker.drift_radius, "with --retrack: drift check search radius [px], 0 = off")
          ->capture_default_str();
      rep->add_option("--max-drift", r.tracker.max_drift, "with --retrack: drift check limit [px]")->capture_default_str();
      rep->add_option("--reacquire-ncc", r.tracker.reacquire_ncc, "with --retrack: re-acquisition min NCC, 0 = off")
          ->capture_default_str();
      rep->add_option("--reacquire-radius", r.tracker.reacquire_radius, "with --retrack: re-acquisition search radius [px]")
          ->capture_default_str();
      rep->add_option("--reacquire-window", r.tracker.reacquire_window, "with --retrack: re-acquisition template side [px]")
          ->capture_default_str();
      rep->add_option("--reacquire-margin", r.tracker.reacquire_margin, "with --retrack: re-acquisition NCC margin")
          ->capture_default_str();
      rep->add_option("--max-median", r.max_median, "acceptance: median error [px]")->capture_default_str();
      rep->add_option("--max-p95", r.max_p95, "acceptance: 95th percentile error [px]")->capture_default_str();
      rep->add_flag("--check", r.check, "exit non-zero when a task misses the acceptance thresholds");
      add_json_flag(*rep, r.json);
      rep->callback(run_track_report);

      CLI::App* vid = app.add_subcommand("video", "one video per episode and camera, keypoints drawn (x4 upscale)");
      vid->add_option("file", video_args.file, "HDF5 dataset")->required();
      vid->add_option("--out", video_args.out, "output directory")->required();
      vid->add_option("--episode", video_args.episode, "only this episode (default: all)");
      vid->add_option("--camera", video_args.camera, "only this camera (default: all)");
      vid->add_option("--format", video_args.format, "avi (MJPG) or mp4")->capture_default_str();
      vid->add_option("--fps", video_args.fps, "frames per second")->capture_default_str();
      vid->callback(run_video);

      CLI::App* fr = app.add_subcommand("frame", "write one frame as PNG");
      fr->add_option("file", frame_args.file, "HDF5 dataset")->required();
      fr->add_option("--out", frame_args.out, "PNG path")->required();
      fr->add_option("--episode", frame_args.episode, "episode index")->capture_default_str();
      fr->add_option("--camera", frame_args.camera, "camera name (default: the first)");
      fr->add_option("--t", frame_args.t, "frame index")->capture_default_str();
      fr->callback(run_frame);
    },
    25);

}  // namespace
}  // namespace dpga::cli
