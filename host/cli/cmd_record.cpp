// `dpga record`: runs the scripted expert and writes the episodes to an HDF5 dataset
// (docs/dataset.md), atomically: a killed run leaves no half-written file.
//   dpga record --task ring --condition demo --episodes 30 --seed 0 --out ring.h5
//               [--video DIR] [--width 128 --height 96] [--cameras front,left,right] [--json]
// --condition demo is the training split: the first half of the episodes at demo position A
// (world 0), the second half at B (world 1). Other conditions cycle through their 10 worlds.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "data/dataset.h"
#include "data/video.h"
#include "sim/expert.h"
#include "sim/record.h"
#include "util/error.h"
#include "util/progress.h"

namespace dpga::cli {
namespace {
namespace fs = std::filesystem;

std::string task = "ring", condition = "demo", out, video_dir, cameras = "front";
int episodes = 30, width = 128, height = 96, world = -1;
double target_jitter = 0, grasp_jitter = 0;
uint64_t seed = 0;
bool json_out = false, successful_only = false;
// --successful-only: failed attempts per episode slot before giving up
constexpr int kMaxAttempts = 10;

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(item);
  return v;
}

void run() {
  sim::task_spec(task);
  const sim::Condition cond = sim::parse_condition(condition);
  require(episodes >= 1, "--episodes must be >= 1");
  require(world < sim::num_worlds(cond), "--world must be < " + std::to_string(sim::num_worlds(cond)));
  sim::EnvOptions env_opt;
  env_opt.width = width;
  env_opt.height = height;
  env_opt.cameras = split_commas(cameras);
  require(target_jitter >= 0 && target_jitter <= sim::kMaxTargetJitter,
          "--target-jitter must be in [0, " + std::to_string(sim::kMaxTargetJitter) + "] m");
  env_opt.target_jitter_m = target_jitter;
  require(grasp_jitter >= 0 && grasp_jitter <= sim::kMaxGraspJitterDeg,
          "--grasp-jitter must be in [0, " + std::to_string(static_cast<int>(sim::kMaxGraspJitterDeg)) + "] degrees");
  require(grasp_jitter == 0 || task == "ring", "--grasp-jitter applies to the ring task only");
  for (const std::string& c : env_opt.cameras) sim::make_camera(c, width, height);  // validates names and size
  if (!video_dir.empty()) {
    std::error_code ec;
    fs::create_directories(video_dir, ec);
    require(fs::is_directory(video_dir), "cannot create video directory '" + video_dir + "'");
  }
  data::DatasetWriter writer(out);
  Progress bar("record " + task + "/" + condition, episodes, true);
  int ok = 0, discarded = 0;
  double sim_s = 0;
  int64_t frames = 0;
  nlohmann::json per = nlohmann::json::array();
  const auto t0 = std::chrono::steady_clock::now();
  for (int e = 0; e < episodes; ++e) {
    sim::EpisodeRequest req;
    req.task = task;
    req.condition = cond;
    req.world_idx = world >= 0 ? world : sim::world_for_episode(cond, e, episodes);
    req.seed = seed + static_cast<uint64_t>(e);
    req.episode_index = e;
    req.env = env_opt;
    req.grasp_jitter_deg = grasp_jitter;
    double s = 0;
    int attempts = 1;
    // Retries of slot e use seeds seed + e + a * episodes: disjoint from every slot's first try.
    data::Episode ep = successful_only
                           ? sim::record_successful_episode(req, kMaxAttempts, static_cast<uint64_t>(episodes),
                                                            sim::record_expert_episode, &attempts, &s)
                           : sim::record_expert_episode(req, &s);
    discarded += attempts - 1;
    data::fill_projected_truth(ep);
    sim_s += s;
    frames += ep.num_steps();
    ok += ep.success;
    writer.append(ep);
    if (!video_dir.empty())
      for (size_t c = 0; c < ep.cameras.size(); ++c) {
        char name[256];
        std::snprintf(name, sizeof(name), "%s_%s_ep%03d_%s.mp4", task.c_str(), condition.c_str(), e,
                      ep.cameras[c].name.c_str());
        data::write_episode_video(ep, static_cast<int>(c), (fs::path(video_dir) / name).string());
      }
    per.push_back({{"episode", e}, {"world_idx", req.world_idx}, {"seed", ep.seed}, {"attempts", attempts},
                   {"success", ep.success}, {"steps", ep.num_steps()}, {"target", {ep.target_x, ep.target_y}}});
    bar.update(e + 1, "success " + std::to_string(ok) + "/" + std::to_string(e + 1));
  }
  writer.commit();
  bar.finish();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double rate = static_cast<double>(ok) / episodes;
  if (json_out) {
    nlohmann::json j = {{"task", task}, {"condition", condition}, {"episodes", episodes}, {"successes", ok},
                        {"success_rate", rate}, {"discarded_failures", discarded}, {"out", out}, {"frames", frames},
                        {"sim_seconds", sim_s}, {"wall_seconds", wall}, {"per_episode", per}};
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%s %s: %d/%d successful (%.1f%%), %lld frames, wrote %s\n", task.c_str(), condition.c_str(), ok,
                episodes, 100.0 * rate, static_cast<long long>(frames), out.c_str());
    if (successful_only) std::printf("  --successful-only: %d failed attempts discarded\n", discarded);
  }
}

Command record_command("record", "run the scripted expert in ODE and write an HDF5 dataset", [](CLI::App& app) {
  app.add_option("--task", task, "ring | cable | particle")->required();
  app.add_option("--condition", condition, "demo (training split) | id | pos-ood | app-ood | pos-app-ood");
  app.add_option("--episodes", episodes, "number of episodes (default 30)");
  app.add_flag("--successful-only", successful_only,
               "keep only successful demonstrations: a failed episode is recorded again at the same world with "
               "seed + episodes, + 2 * episodes, ... (at most 10 tries, then an error)");
  app.add_option("--seed", seed, "seed of episode 0 (episode e uses seed + e)");
  app.add_option("--world", world, "fixed world_idx (default: the split described in --help)");
  app.add_option("--out", out, "output .h5 file")->required();
  app.add_option("--video", video_dir, "also write one video per episode and camera into DIR");
  app.add_option("--width", width, "image width (default 128)");
  app.add_option("--height", height, "image height (default 96)");
  app.add_option("--cameras", cameras, "comma-separated: front,left,right (default front)");
  app.add_option("--target-jitter", target_jitter,
                 "uniform +-M metres on the target object's x, y per episode (default 0: exact positions)");
  app.add_option("--grasp-jitter", grasp_jitter,
                 "ring: the expert's grasp point uniform within +-DEG around the ring from the far side (default 0)");
  add_json_flag(app, json_out);
  app.callback(run);
}, 20);

}  // namespace
}  // namespace dpga::cli
