#include "policy/offline_eval.h"

#include <algorithm>

#include "policy/trainer.h"
#include "util/error.h"
#include "util/progress.h"

namespace dpga::policy {

nlohmann::json OfflineEvalResult::to_json() const {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json per = nlohmann::json::array();
  for (double v : kp_rmse_px_per_keypoint) per.push_back(num(v));
  return {{"episodes", episodes},
          {"windows", windows},
          {"keypoints_compared", keypoints},
          {"kp_rmse_px", num(kp_rmse_px)},
          {"kp_rmse_px_per_keypoint", per},
          {"action_mse", action_mse},
          {"action_mse_per_dim", action_mse_per_dim},
          {"baseline_mse", baseline_mse},
          {"action_mse_raw", action_mse_raw},
          {"baseline_mse_raw", baseline_mse_raw},
          {"mse_ratio", baseline_mse > 0 ? nlohmann::json(action_mse / baseline_mse) : nlohmann::json(nullptr)}};
}

std::vector<int> held_out_episodes(const nlohmann::json& meta) {
  try {
    return meta.at("val_episodes").get<std::vector<int>>();
  } catch (const nlohmann::json::exception&) {
    throw Error("checkpoint has no list of held-out episodes");
  }
}

OfflineEvalResult offline_eval(FloatPolicy& policy, const std::vector<const data::Episode*>& episodes,
                               const OfflineEvalOptions& o) {
  require(!episodes.empty(), "offline evaluation: no episodes to evaluate");
  require(o.stride > 0, "offline evaluation: stride must be positive");
  const PolicyConfig& cfg = policy.config();
  const int To = cfg.obs_horizon, Ta = cfg.action_horizon, Te = cfg.action_execute, Da = cfg.action_dim;
  const int C = cfg.num_cameras(), K = cfg.attention.keypoints_per_camera;
  const Normalizer& an = policy.action_normalizer();
  std::vector<double> mean;
  try {
    mean = policy.meta().at("action_mean").get<std::vector<double>>();
  } catch (const nlohmann::json::exception&) {
    throw Error("checkpoint has no training-set mean action");
  }
  require(static_cast<int>(mean.size()) == Da, "checkpoint's mean action has the wrong size");
  const bool kp_variant = variant_uses_keypoints(policy.variant());
  // mop-* sees markers at the annotated keypoints, as in training (the rollout uses tracked ones).
  const bool mop = policy.variant() == Variant::kMopBox || policy.variant() == Variant::kMopPoint;
  require(!o.override_annotated || kp_variant, "offline evaluation: overrides need a keypoint variant");
  const bool marked = mop || o.override_annotated;

  int64_t total_frames = 0;
  for (const auto* ep : episodes) total_frames += ep->num_steps();
  Progress bar("offline-eval", total_frames, o.progress);
  int64_t done = 0;

  OfflineEvalResult r;
  r.episodes = static_cast<int>(episodes.size());
  std::vector<double> kp_sq(K, 0.0);
  std::vector<int64_t> kp_n(K, 0);
  double se = 0, se_base = 0, se_raw = 0, se_base_raw = 0;
  std::vector<double> se_dim(static_cast<size_t>(Da), 0.0);
  int64_t n_act = 0;
  for (size_t e = 0; e < episodes.size(); ++e) {
    const data::Episode& ep = *episodes[e];
    std::vector<int> cam;
    for (const std::string& name : cfg.cameras) {
      int found = -1;
      for (size_t c = 0; c < ep.cameras.size(); ++c)
        if (ep.cameras[c].name == name) found = static_cast<int>(c);
      require(found >= 0, "offline evaluation: episode has no camera '" + name + "'");
      require(ep.cameras[found].width == cfg.image_width && ep.cameras[found].height == cfg.image_height,
              "offline evaluation: image size differs from the model's");
      cam.push_back(found);
    }
    if (kp_variant || marked)
      for (int c : cam)
        require(c < static_cast<int>(ep.camera_keypoints.size()) && ep.camera_keypoints[c].has_annotation(),
                "offline evaluation: an episode has no keypoint annotation (run dpga annotate first)");
    const int T = ep.num_steps();
    policy.reset();
    for (int t = 0; t < T; ++t) {
      Observation obs;
      for (int c : cam) obs.images.push_back(ep.frame(c, t));
      obs.state.assign(ep.joint_pos.row(t).data(), ep.joint_pos.row(t).data() + cfg.state_dim);
      KeypointOverridePx marks;
      if (marked) {
        marks.pixels.assign(static_cast<size_t>(C) * K * 2, 0.0);
        marks.mask.assign(static_cast<size_t>(C) * K, 0);
        for (int ci = 0; ci < C; ++ci)
          for (int k = 0; k < K; ++k) {
            const auto& ck = ep.camera_keypoints[cam[ci]];
            if (!ck.valid(t, k, K)) continue;
            marks.pixels[(ci * K + k) * 2] = ck.annotated(t, 2 * k);
            marks.pixels[(ci * K + k) * 2 + 1] = ck.annotated(t, 2 * k + 1);
            marks.mask[ci * K + k] = 1;
          }
      }
      const std::vector<double> kp = policy.observe(obs, marked ? &marks : nullptr);
      bar.update(++done);
      if (t % o.stride != 0) continue;
      if (kp_variant && !kp.empty())
        for (int ci = 0; ci < C; ++ci) {
          const auto& ck = ep.camera_keypoints[cam[ci]];
          for (int k = 0; k < K; ++k) {
            if (!ck.valid(t, k, K)) continue;
            const double du = kp[(ci * K + k) * 2] - ck.annotated(t, 2 * k);
            const double dv = kp[(ci * K + k) * 2 + 1] - ck.annotated(t, 2 * k + 1);
            kp_sq[k] += du * du + dv * dv;
            ++kp_n[k];
          }
        }
      // Training's window rule: the chunk overhangs the episode by fewer than action_execute steps.
      if (t + Ta - To + 1 > T + Te - 1) continue;
      // Noise per window from (seed, episode, t): reproducible and independent of the stride.
      const uint64_t seed = step_stream_seed(o.seed, (static_cast<uint64_t>(e) << 32) | static_cast<uint32_t>(t),
                                             StreamPurpose::kValidation);
      const PolicyAction a = policy.sample(seed);
      for (int s = 0; s < Ta; ++s) {
        const int ts = std::clamp(t - (To - 1) + s, 0, T - 1);
        for (int i = 0; i < Da; ++i) {
          const double demo = ep.actions(ts, i), pred = a.actions[s * Da + i];
          const double dn = an.normalize(i, pred) - an.normalize(i, demo);
          const double bn = an.normalize(i, mean[i]) - an.normalize(i, demo);
          se += dn * dn, se_base += bn * bn;
          se_dim[i] += dn * dn;
          se_raw += (pred - demo) * (pred - demo), se_base_raw += (mean[i] - demo) * (mean[i] - demo);
          ++n_act;
        }
      }
      ++r.windows;
    }
  }
  bar.finish();
  double sq = 0;
  int64_t n = 0;
  for (int k = 0; k < K; ++k) {
    r.kp_rmse_px_per_keypoint.push_back(kp_n[k] > 0 ? std::sqrt(kp_sq[k] / kp_n[k]) : NAN);
    sq += kp_sq[k], n += kp_n[k];
  }
  if (!kp_variant) r.kp_rmse_px_per_keypoint.clear();
  r.keypoints = n;
  r.kp_rmse_px = n > 0 ? std::sqrt(sq / n) : NAN;
  require(n_act > 0, "offline evaluation: the episodes are too short for one action window");
  r.action_mse = se / n_act, r.baseline_mse = se_base / n_act;
  for (int i = 0; i < Da; ++i) r.action_mse_per_dim.push_back(se_dim[i] / (n_act / Da));
  r.action_mse_raw = se_raw / n_act, r.baseline_mse_raw = se_base_raw / n_act;
  return r;
}

}  // namespace dpga::policy
