// `dpga sim ...`: the simulation on its own.
//   fk --q q1,...,q6 [--json]                   flange pose of the UR5e (DH model)
//   run --task T --condition C [--world I] [--seed S] [--episodes N] [--json]
//                                               scripted expert without rendering: success rate
//   preview --out PNG [--width W --height H]    contact sheet, first frame of task x condition
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "cli/command.h"
#include "data/image_io.h"
#include "sim/env.h"
#include "sim/expert.h"
#include "util/error.h"
#include "util/progress.h"

namespace dpga::cli {
namespace {

// ------------------------------------------------------------------ fk

std::string fk_q;
bool fk_json = false;

sim::JointVector parse_joints(const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    size_t used = 0;
    double x = 0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < item.size() && std::isspace(static_cast<unsigned char>(item[used]))) ++used;
    require(!item.empty() && used == item.size() && std::isfinite(x), "--q: '" + item + "' is not a number");
    v.push_back(x);
  }
  require(v.size() == 6, "--q needs 6 comma-separated joint angles [rad], got " + std::to_string(v.size()));
  sim::JointVector q;
  for (int i = 0; i < 6; ++i) q[i] = v[i];
  return q;
}

void run_fk() {
  const sim::JointVector q = parse_joints(fk_q);
  const Eigen::Isometry3d T = sim::forward_kinematics(q);
  const Eigen::Quaterniond quat(T.linear());
  const Eigen::Vector3d p = T.translation();
  if (fk_json) {
    nlohmann::json j;
    j["q"] = std::vector<double>(q.data(), q.data() + 6);
    j["position"] = {p.x(), p.y(), p.z()};
    nlohmann::json R = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) R.push_back({T.linear()(r, 0), T.linear()(r, 1), T.linear()(r, 2)});
    j["rotation"] = R;
    j["quaternion_wxyz"] = {quat.w(), quat.x(), quat.y(), quat.z()};
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("position [m]  %.6f %.6f %.6f\n", p.x(), p.y(), p.z());
    std::printf("quaternion    w %.6f x %.6f y %.6f z %.6f\n", quat.w(), quat.x(), quat.y(), quat.z());
    for (int r = 0; r < 3; ++r)
      std::printf("R[%d]          %9.6f %9.6f %9.6f\n", r, T.linear()(r, 0), T.linear()(r, 1), T.linear()(r, 2));
  }
}

// ------------------------------------------------------------------ run

std::string run_task = "ring", run_condition = "id";
int run_world = -1, run_episodes = 1;
uint64_t run_seed = 0;
bool run_json = false, run_verbose = false;
double run_dt = 0.002;
int run_iterations = 40;

void run_run() {
  const sim::Condition cond = sim::parse_condition(run_condition);
  sim::task_spec(run_task);
  require(run_episodes >= 1, "--episodes must be >= 1");
  sim::EnvOptions opt;
  opt.render = false;
  opt.physics.physics_dt = run_dt;
  opt.physics.solver_iterations = run_iterations;
  int ok = 0;
  nlohmann::json eps = nlohmann::json::array();
  Progress bar("sim run " + run_task + "/" + run_condition, run_episodes, !run_json);
  for (int e = 0; e < run_episodes; ++e) {
    const int world = run_world >= 0 ? run_world : e % sim::num_worlds(cond);
    const uint64_t seed = run_seed + e;
    sim::Env env(run_task, cond, world, seed, opt);
    env.reset();
    sim::Expert expert(env, seed);
    while (!expert.finished() && !env.done()) {
      env.step(expert.act(env));
      if (run_verbose) {
        const auto kp = env.keypoints_world();
        const Eigen::Vector3d tcp = env.arm().tcp_pose().translation();
        std::fprintf(stderr, "t=%.1f tcp %.3f %.3f %.3f grip %.2f kp0 %.3f %.3f %.3f progress %.2f\n", env.time(),
                     tcp.x(), tcp.y(), tcp.z(), env.state()[6], kp[0].x(), kp[0].y(), kp[0].z(), env.task().progress());
      }
    }
    ok += env.success();
    eps.push_back({{"world_idx", world}, {"seed", seed}, {"success", env.success()},
                   {"progress", env.task().progress()}, {"steps", env.steps()}});
    bar.update(e + 1, "success " + std::to_string(ok) + "/" + std::to_string(e + 1));
  }
  bar.finish();
  const double rate = static_cast<double>(ok) / run_episodes;
  if (run_json) {
    nlohmann::json j = {{"task", run_task}, {"condition", run_condition}, {"episodes", run_episodes},
                        {"successes", ok}, {"success_rate", rate}, {"per_episode", eps}};
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%s %s: %d/%d successful (%.1f%%)\n", run_task.c_str(), run_condition.c_str(), ok, run_episodes,
                100 * rate);
  }
}

// ------------------------------------------------------------------ preview

std::string preview_out;
int preview_w = 256, preview_h = 192;
uint64_t preview_seed = 0;

void run_preview() {
  require(!preview_out.empty(), "--out is required");
  const std::vector<std::string> conds = {"id", "pos-ood", "app-ood", "pos-app-ood"};
  const std::vector<std::string>& tasks = sim::task_names();
  const int label_h = 14, margin = 2;
  const int W = static_cast<int>(conds.size()) * (preview_w + margin) + margin;
  const int H = static_cast<int>(tasks.size()) * (preview_h + label_h + margin) + margin;
  cv::Mat sheet(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  sim::EnvOptions opt;
  opt.width = preview_w;
  opt.height = preview_h;
  for (size_t t = 0; t < tasks.size(); ++t) {
    for (size_t c = 0; c < conds.size(); ++c) {
      sim::Env env(tasks[t], sim::parse_condition(conds[c]), 0, preview_seed, opt);
      const sim::Observation obs = env.reset();
      cv::Mat img(preview_h, preview_w, CV_8UC3, const_cast<uint8_t*>(obs.rgb[0].data()));
      const int x0 = margin + static_cast<int>(c) * (preview_w + margin);
      const int y0 = margin + static_cast<int>(t) * (preview_h + label_h + margin);
      img.copyTo(sheet(cv::Rect(x0, y0 + label_h, preview_w, preview_h)));
      // Keypoint truth: dynamic red ring, static blue ring.
      const auto kps = env.keypoints_world();
      for (size_t k = 0; k < kps.size(); ++k) {
        Eigen::Vector2d uv;
        if (!env.cameras()[0].project(kps[k], uv)) continue;
        const cv::Scalar col = env.keypoints()[k].dynamic ? cv::Scalar(255, 40, 40) : cv::Scalar(40, 80, 255);
        cv::circle(sheet, cv::Point(x0 + int(std::lround(uv.x())), y0 + label_h + int(std::lround(uv.y()))), 4, col, 1,
                   cv::LINE_AA);
      }
      cv::putText(sheet, tasks[t] + " / " + conds[c], cv::Point(x0 + 2, y0 + label_h - 3), cv::FONT_HERSHEY_SIMPLEX,
                  0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
  }
  data::save_png(preview_out, sheet.data, W, H);
  std::printf("wrote %s (%dx%d)\n", preview_out.c_str(), W, H);
}

Command sim_command("sim", "UR5e kinematics, expert runs without rendering, preview sheet", [](CLI::App& app) {
  app.require_subcommand(1);
  CLI::App* fk = app.add_subcommand("fk", "flange pose for joint angles (DH model)");
  fk->add_option("--q", fk_q, "q1,...,q6 [rad]")->required();
  add_json_flag(*fk, fk_json);
  fk->callback(run_fk);
  CLI::App* run = app.add_subcommand("run", "run the scripted expert (no rendering) and report success");
  run->add_option("--task", run_task, "ring | cable | particle");
  run->add_option("--condition", run_condition, "demo | id | pos-ood | app-ood | pos-app-ood");
  run->add_option("--world", run_world, "world_idx (default: cycle through the condition's worlds)");
  run->add_option("--seed", run_seed, "seed of the first episode (episode e uses seed + e)");
  run->add_option("--episodes", run_episodes, "number of episodes");
  run->add_option("--dt", run_dt, "physics step [s]");
  run->add_option("--iterations", run_iterations, "solver iterations");
  run->add_flag("--verbose", run_verbose, "print the TCP and keypoint every step");
  add_json_flag(*run, run_json);
  run->callback(run_run);
  CLI::App* pv = app.add_subcommand("preview", "contact sheet: first frame of each task x condition");
  pv->add_option("--out", preview_out, "PNG file")->required();
  pv->add_option("--width", preview_w, "frame width");
  pv->add_option("--height", preview_h, "frame height");
  pv->add_option("--seed", preview_seed, "seed");
  pv->callback(run_preview);
}, 10);

}  // namespace
}  // namespace dpga::cli
