// `dpga annotate DATASET`: first-frame keypoint clicks (oracle = projected truth + click noise,
// or an interactive OpenCV window), then LK tracking of the dynamic keypoints through every
// frame; the dataset is rewritten atomically (in place unless --out is given).
#include <cstdio>

#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "data/annotate.h"
#include "data/dataset.h"
#include "data/track_report.h"
#include "data/tracker.h"
#include "util/error.h"
#include "util/progress.h"

namespace dpga::cli {
namespace {

struct AnnotateArgs {
  std::string dataset, out;
  bool oracle = false, interactive = false, json = false;
  data::OracleClickOptions click;
  int scale = 6;
  int deflate = 1;
  data::TrackerParams tracker;
} args;

void add_tracker_options(CLI::App& app, data::TrackerParams& p) {
  app.add_option("--window", p.window, "LK window side [px], odd")->capture_default_str();
  app.add_option("--levels", p.levels, "LK pyramid levels above full resolution")->capture_default_str();
  app.add_option("--iterations", p.max_iterations, "LK iterations per level")->capture_default_str();
  app.add_option("--fb-threshold", p.fb_threshold, "forward-backward error above which a track is lost [px]")
      ->capture_default_str();
  app.add_option("--min-eig", p.min_eig, "LK minimum eigenvalue threshold")->capture_default_str();
  app.add_option("--border", p.border, "margin to the image edge below which a track is lost [px]")
      ->capture_default_str();
  app.add_option("--color", p.color, "track on RGB (1) or grey (0)")->capture_default_str();
  app.add_option("--min-ncc", p.min_template_ncc, "occlusion check: min NCC to the frame-0 patch, 0 = off")
      ->capture_default_str();
  app.add_option("--min-step-ncc", p.min_step_ncc, "appearance check: min NCC to the previous frame's patch, 0 = off")
      ->capture_default_str();
  app.add_option("--anchor-jump", p.anchor_jump, "frame-0 drift correction limit [px], 0 = off")->capture_default_str();
  app.add_option("--drift-radius", p.drift_radius, "drift check: frame-0 template search radius [px], 0 = off")
      ->capture_default_str();
  app.add_option("--max-drift", p.max_drift, "drift check: best template match this far away loses the track [px]")
      ->capture_default_str();
  app.add_option("--reacquire-ncc", p.reacquire_ncc, "re-acquisition after a loss: min NCC to the frame-0 template, 0 = off")
      ->capture_default_str();
  app.add_option("--reacquire-radius", p.reacquire_radius, "re-acquisition search radius around the last position [px]")
      ->capture_default_str();
  app.add_option("--reacquire-window", p.reacquire_window, "re-acquisition search template side [px], odd")
      ->capture_default_str();
  app.add_option("--reacquire-margin", p.reacquire_margin, "re-acquisition NCC margin over the best look-alike")
      ->capture_default_str();
}

void run() {
  using namespace dpga::data;
  require(args.oracle != args.interactive, "choose exactly one of --oracle and --interactive");
  if (args.interactive) require_display();
  validate_tracker_params(args.tracker);
  require(args.click.noise_px >= 0, "--click-noise must be >= 0 px");
  const DatasetInfo info = read_dataset_info(args.dataset);
  bool has_frames = false;
  for (int t : info.num_steps) has_frames = has_frames || t > 0;
  require(info.num_episodes > 0 && !info.camera_names.empty() && has_frames,
          "'" + args.dataset + "' has no frames to annotate (" + std::to_string(info.num_episodes) + " episodes, " +
              std::to_string(info.camera_names.size()) + " cameras)");
  require(!info.keypoints.empty(), "'" + args.dataset + "' defines no keypoints to annotate");
  const std::string out = args.out.empty() ? args.dataset : args.out;
  DatasetWriter writer(out, DatasetWriteOptions{args.deflate});

  const nlohmann::json provenance = {
      {"mode", args.oracle ? "oracle" : "interactive"},
      {"click_noise_px", args.oracle ? args.click.noise_px : 0.0},
      {"seed", args.click.seed},
      {"tracker", "opencv calcOpticalFlowPyrLK"},
      {"window", args.tracker.window},
      {"levels", args.tracker.levels},
      {"iterations", args.tracker.max_iterations},
      {"fb_threshold_px", args.tracker.fb_threshold},
      {"min_eig", args.tracker.min_eig},
      {"border_px", args.tracker.border},
      {"color", args.tracker.color},
      {"anchor_jump_px", args.tracker.anchor_jump},
      {"min_template_ncc", args.tracker.min_template_ncc},
      {"min_step_ncc", args.tracker.min_step_ncc},
      {"drift_radius_px", args.tracker.drift_radius},
      {"max_drift_px", args.tracker.max_drift},
      {"reacquire_ncc", args.tracker.reacquire_ncc},
      {"reacquire_radius_px", args.tracker.reacquire_radius},
      {"reacquire_window", args.tracker.reacquire_window},
      {"reacquire_margin", args.tracker.reacquire_margin},
      {"reacquire_max_shift_px", args.tracker.reacquire_max_shift}};
  TrackReport report;
  int clicked = 0, skipped = 0;
  Progress progress("annotate", info.num_episodes);
  for (int i = 0; i < info.num_episodes; ++i) {
    Episode ep = read_episode(args.dataset, i);
    require(!ep.cameras.empty(), "episode " + std::to_string(i) + " has no camera frames to annotate");
    for (int c = 0; c < static_cast<int>(ep.cameras.size()); ++c) {
      FirstFrameClicks clicks;
      if (args.oracle) {
        clicks = oracle_clicks(ep, c, args.click);
      } else {
        const std::string title = "dpga annotate: episode " + std::to_string(i + 1) + "/" +
                                  std::to_string(info.num_episodes) + " camera " + ep.cameras[c].name;
        std::optional<FirstFrameClicks> got = interactive_clicks(ep, c, title, args.scale);
        if (!got) throw Error("annotation aborted (q): nothing written, '" + out + "' is unchanged");
        clicks = *got;
      }
      for (const auto& k : clicks) (k ? clicked : skipped)++;
      annotate_camera(ep, c, clicks, args.tracker);
    }
    ep.annotation_provenance = provenance.dump();
    report.add(ep);
    writer.append(ep);
    progress.update(i + 1);
  }
  writer.commit();
  progress.finish();

  std::vector<TrackQuality> tasks = report.per_task();
  if (args.json) {
    nlohmann::json j = {{"dataset", out},
                        {"episodes", info.num_episodes},
                        {"cameras", info.camera_names},
                        {"clicked", clicked},
                        {"skipped", skipped},
                        {"mode", args.oracle ? "oracle" : "interactive"},
                        {"click_noise_px", args.click.noise_px},
                        {"seed", args.click.seed},
                        {"annotation", provenance},
                        {"per_task", nlohmann::json::array()}};
    for (const TrackQuality& q : tasks) j["per_task"].push_back(q.to_json());
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("annotated %d episodes x %zu cameras: %d keypoints clicked, %d skipped -> %s\n", info.num_episodes,
                info.camera_names.size(), clicked, skipped, out.c_str());
    std::printf("%s", format_track_table(tasks, 1.0, 3.0).c_str());
  }
}

Command annotate_command(
    "annotate", "first-frame keypoint clicks (oracle or interactive) + LK tracking, written into the dataset",
    [](CLI::App& app) {
      app.add_option("dataset", args.dataset, "HDF5 dataset (from dpga record)")->required();
      app.add_option("--out", args.out, "write the annotated dataset here (default: in place)");
      app.add_flag("--oracle", args.oracle, "click at the projected truth + Gaussian noise (headless)");
      app.add_option("--click-noise", args.click.noise_px, "oracle click noise sigma per axis [px]")
          ->capture_default_str();
      app.add_option("--seed", args.click.seed, "oracle click noise seed")->capture_default_str();
      app.add_flag("--interactive", args.interactive,
                   "click in an OpenCV window: left click places, u undo, s skip, n/Enter next, q abort");
      app.add_option("--scale", args.scale, "interactive window enlargement")->capture_default_str();
      app.add_option("--deflate", args.deflate, "image compression level of the written dataset (0-9)")
          ->capture_default_str();
      add_tracker_options(app, args.tracker);
      add_json_flag(app, args.json);
      app.callback(run);
    },
    20);

}  // namespace
}  // namespace dpga::cli
