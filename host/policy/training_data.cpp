#include "policy/training_data.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"
#include "util/hash.h"

namespace dpga::policy {

void image_to_network(const uint8_t* hwc, int H, int W, float* chw) {
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      for (int ch = 0; ch < 3; ++ch)
        chw[(static_cast<size_t>(ch) * H + y) * W + x] = (hwc[(static_cast<size_t>(y) * W + x) * 3 + ch] - 128) / 128.f;
}

Normalizer Normalizer::fit(const std::vector<const data::RowMatrixXd*>& mats) {
  require(!mats.empty() && mats[0]->cols() > 0, "normalizer: no data");
  const int d = static_cast<int>(mats[0]->cols());
  Normalizer n;
  n.min.assign(d, INFINITY);
  n.max.assign(d, -INFINITY);
  for (const auto* m : mats) {
    require(m->cols() == d, "normalizer: inconsistent dimensions");
    for (int r = 0; r < m->rows(); ++r)
      for (int i = 0; i < d; ++i) {
        n.min[i] = std::min(n.min[i], (*m)(r, i));
        n.max[i] = std::max(n.max[i], (*m)(r, i));
      }
  }
  return n;
}

double Normalizer::scale(int i) const {
  double range = max[i] - min[i];
  return range < 1e-4 ? 0.0 : 2.0 / range;
}

float Normalizer::normalize(int i, double x) const {
  double s = scale(i);
  return s == 0.0 ? 0.f : static_cast<float>((x - min[i]) * s - 1.0);
}

double Normalizer::unnormalize(int i, float y) const {
  double s = scale(i);
  return s == 0.0 ? 0.5 * (min[i] + max[i]) : (static_cast<double>(y) + 1.0) / s + min[i];
}

nlohmann::json Normalizer::to_json() const { return {{"min", min}, {"max", max}}; }

Normalizer Normalizer::from_json(const nlohmann::json& j) {
  Normalizer n;
  n.min = j.at("min").get<std::vector<double>>();
  n.max = j.at("max").get<std::vector<double>>();
  require(n.min.size() == n.max.size(), "normalizer: min/max sizes differ");
  return n;
}

TrainingData::TrainingData(const std::vector<data::Episode>& episodes, const PolicyConfig& cfg, bool needs_kp)
    : eps_(&episodes), cfg_(cfg), keypoints_(needs_kp) {
  require(!episodes.empty(), "training data: the dataset has no episodes");
  const data::Episode& e0 = episodes.front();
  for (const std::string& name : cfg.cameras) {
    int found = -1;
    for (size_t c = 0; c < e0.cameras.size(); ++c)
      if (e0.cameras[c].name == name) found = static_cast<int>(c);
    require(found >= 0, "training data: the dataset has no camera '" + name + "' named in the config");
    cam_index_.push_back(found);
  }
  std::vector<const data::RowMatrixXd*> states, actions;
  hash_ = kFnv64Offset;
  for (size_t e = 0; e < episodes.size(); ++e) {
    const data::Episode& ep = episodes[e];
    const std::string where = "training data: episode " + std::to_string(e);
    require(ep.num_steps() > 0, where + " has no frames");
    require(ep.joint_pos.cols() == cfg.state_dim, where + ": state dim differs from the config");
    require(ep.actions.cols() == cfg.action_dim, where + ": action dim differs from the config");
    require(ep.num_keypoints() == cfg.attention.keypoints_per_camera || !needs_kp,
            where + ": keypoint count differs from the config");
    for (int c : cam_index_) {
      require(c < static_cast<int>(ep.cameras.size()), where + ": camera missing");
      require(ep.cameras[c].width == cfg.image_width && ep.cameras[c].height == cfg.image_height,
              where + ": image size " + std::to_string(ep.cameras[c].width) + "x" +
                  std::to_string(ep.cameras[c].height) + " differs from the config");
      if (needs_kp)
        require(c < static_cast<int>(ep.camera_keypoints.size()) && ep.camera_keypoints[c].has_annotation(),
                where + " has no keypoint annotation (run dpga annotate first)");
      hash_ = fnv1a64(hash_, ep.rgb[c].data(), ep.rgb[c].size());
      if (needs_kp) {
        const auto& ck = ep.camera_keypoints[c];
        hash_ = fnv1a64(hash_, ck.annotated.data(), sizeof(double) * ck.annotated.size());
        hash_ = fnv1a64(hash_, ck.status.data(), ck.status.size());
      }
    }
    hash_ = fnv1a64(hash_, ep.joint_pos.data(), sizeof(double) * ep.joint_pos.size());
    hash_ = fnv1a64(hash_, ep.actions.data(), sizeof(double) * ep.actions.size());
    states.push_back(&ep.joint_pos);
    actions.push_back(&ep.actions);
    for (int t = 0; t < ep.num_steps(); ++t)
      // The chunk may run past the end by at most action_execute - 1 padded steps (DP's pad_after).
      if (t + cfg.action_horizon - cfg.obs_horizon + 1 <= ep.num_steps() + cfg.action_execute - 1)
        index_.push_back({static_cast<int>(e), t});
  }
  require(!index_.empty(), "training data: episodes are too short for the action horizon");
  state_norm_ = Normalizer::fit(states);
  action_norm_ = Normalizer::fit(actions);
}

void TrainingData::set_normalizers(const Normalizer& state, const Normalizer& action) {
  require(static_cast<int>(state.min.size()) == cfg_.state_dim && static_cast<int>(action.min.size()) == cfg_.action_dim,
          "normalizer dimensions differ from the config");
  state_norm_ = state;
  action_norm_ = action;
}

void TrainingData::fill(const int* ids, int n, Batch& out) const {
  const int To = cfg_.obs_horizon, Ta = cfg_.action_horizon, C = cfg_.num_cameras();
  const int K = cfg_.attention.keypoints_per_camera, H = cfg_.image_height, W = cfg_.image_width;
  const int Ds = cfg_.state_dim, Da = cfg_.action_dim;
  const size_t img = static_cast<size_t>(3) * H * W;
  out.B = n;
  out.images.resize(static_cast<size_t>(n) * To * C * img);
  out.state.resize(static_cast<size_t>(n) * To * Ds);
  out.actions.resize(static_cast<size_t>(n) * Ta * Da);
  out.keypoints.assign(static_cast<size_t>(n) * To * C * K * 2, 0.f);
  out.kp_valid.assign(static_cast<size_t>(n) * To * C * K, 0.f);
  for (int b = 0; b < n; ++b) {
    const Window w = index_.at(ids[b]);
    const data::Episode& ep = (*eps_)[w.episode];
    const int T = ep.num_steps();
    auto clampt = [T](int t) { return std::clamp(t, 0, T - 1); };
    for (int o = 0; o < To; ++o) {
      const int t = clampt(w.t - (To - 1) + o);
      for (int i = 0; i < Ds; ++i) out.state[(static_cast<size_t>(b) * To + o) * Ds + i] = state_norm_.normalize(i, ep.joint_pos(t, i));
      for (int ci = 0; ci < C; ++ci) {
        const int c = cam_index_[ci];
        const uint8_t* src = ep.frame(c, t);
        float* dst = &out.images[((static_cast<size_t>(b) * To + o) * C + ci) * img];
        image_to_network(src, H, W, dst);
        if (keypoints_) {
          const auto& ck = ep.camera_keypoints[c];
          for (int k = 0; k < K; ++k) {
            const size_t kb = (((static_cast<size_t>(b) * To + o) * C + ci) * K + k);
            if (!ck.valid(t, k, K)) continue;
            out.keypoints[kb * 2 + 0] = pixel_to_unit(ck.annotated(t, 2 * k + 0), W);
            out.keypoints[kb * 2 + 1] = pixel_to_unit(ck.annotated(t, 2 * k + 1), H);
            out.kp_valid[kb] = 1.f;
          }
        }
      }
    }
    // The chunk starts at the first observation step (DP convention).
    for (int a = 0; a < Ta; ++a) {
      const int t = clampt(w.t - (To - 1) + a);
      for (int i = 0; i < Da; ++i) out.actions[(static_cast<size_t>(b) * Ta + a) * Da + i] = action_norm_.normalize(i, ep.actions(t, i));
    }
  }
}

}  // namespace dpga::policy
