// `dpga offline-eval`: keypoint RMSE and sampler action MSE of a checkpoint on held-out episodes
// (policy/offline_eval.h).
#include <omp.h>

#include <cstdio>
#include <filesystem>

#include "cli/command.h"
#include "data/dataset.h"
#include "policy/offline_eval.h"
#include "policy/trainer.h"
#include "util/error.h"

namespace dpga::cli {
namespace {

struct Args {
  std::string ckpt, data;
  std::vector<int> episodes;
  int stride = 1, threads = 2, ddim_steps = 0;
  double ddim_eta = -1;
  uint64_t seed = 0;
  bool raw_weights = false, ddpm = false, json = false, quiet = false, override_annotated = false;
} args;

void run_offline_eval() {
  using namespace dpga::policy;
  require(std::filesystem::exists(args.ckpt), "checkpoint '" + args.ckpt + "' does not exist");
  require(std::filesystem::exists(args.data), "dataset '" + args.data + "' does not exist");
  require(args.threads > 0, "--threads must be positive");
  omp_set_num_threads(args.threads);
  FloatPolicyOptions po;
  po.use_ema = !args.raw_weights;
  po.sampler = args.ddpm ? SamplerKind::kDdpm : SamplerKind::kDdim;
  po.ddim_steps = args.ddim_steps;
  require(args.ddim_eta <= 1, "--ddim-eta must be in [0, 1]");
  po.ddim_eta = args.ddim_eta;
  const Checkpoint ckpt = load_checkpoint(args.ckpt);
  FloatPolicy policy(ckpt, po);
  const bool diffusion = variant_is_diffusion(policy.variant());  // (FloatPolicy refuses sampler options for act)
  std::vector<int> ids = args.episodes.empty() ? held_out_episodes(ckpt.meta) : args.episodes;
  require(!ids.empty(), "the checkpoint's run held out no episodes: pass --episodes");
  const data::DatasetInfo info = data::read_dataset_info(args.data);
  std::vector<data::Episode> eps;
  for (int e : ids) {
    require(e >= 0 && e < info.num_episodes,
            "episode " + std::to_string(e) + " is not in the dataset (" + std::to_string(info.num_episodes) + " episodes)");
    eps.push_back(data::read_episode(args.data, e));
  }
  std::vector<const data::Episode*> ptrs;
  for (const auto& e : eps) ptrs.push_back(&e);
  OfflineEvalOptions o;
  o.stride = args.stride;
  o.seed = args.seed;
  o.progress = !args.quiet && !args.json;
  o.override_annotated = args.override_annotated;
  const OfflineEvalResult r = offline_eval(policy, ptrs, o);
  nlohmann::json j = r.to_json();
  j["checkpoint"] = args.ckpt;
  j["variant"] = variant_name(policy.variant());
  j["step"] = ckpt.meta.value("step", 0);
  j["episode_ids"] = ids;
  j["sampler"] = !diffusion ? "none" : args.ddpm ? "ddpm" : "ddim";
  j["override_annotated"] = args.override_annotated;
  j["weights"] = args.raw_weights ? "raw" : "ema";
  if (args.json) {
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("offline eval of %s (%s, step %lld) on %d held-out episodes, %d windows:\n", args.ckpt.c_str(),
              variant_name(policy.variant()).c_str(), static_cast<long long>(ckpt.meta.value("step", 0)), r.episodes,
              r.windows);
  if (std::isfinite(r.kp_rmse_px)) {
    std::printf("  keypoint RMSE %.3f px (%dx%d) over %lld keypoints;", r.kp_rmse_px, policy.config().image_width,
                policy.config().image_height, static_cast<long long>(r.keypoints));
    for (size_t k = 0; k < r.kp_rmse_px_per_keypoint.size(); ++k) std::printf(" k%zu %.3f", k, r.kp_rmse_px_per_keypoint[k]);
    std::printf("\n");
  } else {
    std::printf("  keypoint RMSE: n/a (variant without keypoints)\n");
  }
  std::printf("  action MSE %s %.5f vs constant-mean baseline %.5f (normalised [-1,1]); ratio %.3f\n",
              !diffusion ? "(one pass)" : args.ddpm ? "DDPM" : "DDIM", r.action_mse, r.baseline_mse, r.action_mse / r.baseline_mse);
  std::printf("  raw units: %.6f vs %.6f\n", r.action_mse_raw, r.baseline_mse_raw);
  std::printf("  per action dimension (normalised):");
  for (double v : r.action_mse_per_dim) std::printf(" %.5f", v);
  std::printf("\n");
}

Command offline_eval_command("offline-eval", "keypoint RMSE and sampler action MSE of a checkpoint on held-out episodes",
                             [](CLI::App& app) {
  app.add_option("--ckpt", args.ckpt, "checkpoint (dpga train: RUNDIR/final.ckpt or last.ckpt)")->required();
  app.add_option("--data", args.data, "the dataset it was trained on")->required();
  app.add_option("--episodes", args.episodes, "dataset episode indices (default: the run's held-out episodes)")->delimiter(',');
  app.add_option("--stride", args.stride, "evaluate every N-th frame")->capture_default_str();
  app.add_option("--seed", args.seed, "sampler noise seed")->capture_default_str();
  app.add_option("--threads", args.threads, "OpenMP threads")->capture_default_str();
  app.add_option("--ddim-steps", args.ddim_steps, "DDIM steps (default: the config's)");
  app.add_option("--ddim-eta", args.ddim_eta, "DDIM eta in [0, 1] (default: the config's)");
  app.add_flag("--override-annotated", args.override_annotated,
               "condition through the override path at the annotated keypoints (keypoint variants)");
  app.add_flag("--ddpm", args.ddpm, "sample with the full DDPM instead of DDIM");
  app.add_flag("--raw-weights", args.raw_weights, "use the raw instead of the EMA weights");
  app.add_flag("--quiet", args.quiet, "no progress bar");
  add_json_flag(app, args.json);
  app.callback(run_offline_eval);
}, 310);

}  // namespace
}  // namespace dpga::cli
