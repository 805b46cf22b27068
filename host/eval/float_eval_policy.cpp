// EvalPolicy over a float checkpoint; keypoint tracking with the target's fixed-point LK tracker.
#include <cmath>
#include <filesystem>

#include "dpga/dpga.h"
#include "data/dataset.h"
#include "eval/eval_policy.h"
#include "policy/float_policy.h"
#include "util/error.h"

namespace dpga::eval {
namespace {

int32_t to_q16(double v) { return static_cast<int32_t>(std::lround(v * 65536.0)); }

policy::FloatPolicyOptions options_of(const FloatSampling& s) {
  require(s.ddim_steps >= 0, "DDIM steps must be >= 0");
  policy::FloatPolicyOptions o;
  o.sampler = s.ddpm ? policy::SamplerKind::kDdpm : policy::SamplerKind::kDdim;
  o.ddim_steps = s.ddim_steps;
  o.ddim_eta = s.ddim_eta;
  o.noise = s.target_noise ? policy::NoiseSource::kTarget : policy::NoiseSource::kHost;
  return o;
}

class FloatEvalPolicy : public EvalPolicy {
 public:
  FloatEvalPolicy(const std::string& path, const FloatSampling& sampling) : fp_(path, options_of(sampling)) {
    const policy::PolicyConfig& c = fp_.config();
    info_.path = path;
    info_.kind = "float";
    info_.variant = policy::variant_name(fp_.variant());
    info_.cameras = c.cameras;
    info_.width = c.image_width;
    info_.height = c.image_height;
    info_.keypoints = c.attention.keypoints_per_camera;
    info_.obs_horizon = c.obs_horizon;
    info_.action_horizon = c.action_horizon;
    info_.action_execute = c.action_execute;
    info_.state_dim = c.state_dim;
    info_.action_dim = c.action_dim;
    info_.predicts_keypoints = policy::variant_uses_keypoints(fp_.variant());
    info_.uses_overrides = info_.predicts_keypoints || fp_.variant() == policy::Variant::kMopBox ||
                           fp_.variant() == policy::Variant::kMopPoint;
    const auto& m = fp_.meta();
    if (m.contains("seed") && m["seed"].is_number_unsigned())
      info_.training_seed = static_cast<int64_t>(m["seed"].get<uint64_t>());
    // An exported checkpoint states its task; otherwise it names its dataset, which knows it.
    if (m.contains("task") && m["task"].is_string()) {
      info_.task = m["task"].get<std::string>();
    } else if (m.contains("dataset") && m["dataset"].is_string()) {
      const std::string ds = m["dataset"].get<std::string>();
      std::error_code ec;
      if (!ds.empty() && std::filesystem::exists(ds, ec)) {
        try {
          info_.task = data::read_dataset_info(ds).task;
        } catch (const std::exception&) {
          info_.task = "";
        }
      }
    }
    const TrackerConfig tc = tracker_default_config(info_.width, info_.height);
    const int C = static_cast<int>(info_.cameras.size());
    trackers_.resize(C);
    tracker_mem_.resize(C);
    gray_.resize(C);
    for (int i = 0; i < C; ++i) {
      tracker_mem_[i].resize(tracker_state_size(tc));
      require(tracker_init(&trackers_[i], tc, tracker_mem_[i].data(), tracker_mem_[i].size()) == kOk,
              "tracker init failed for " + std::to_string(info_.width) + "x" + std::to_string(info_.height));
      gray_[i].resize(static_cast<size_t>(info_.width) * info_.height);
    }
  }

  const PolicyInfo& info() const override { return info_; }

  void reset(const Overrides& o) override {
    const int C = static_cast<int>(info_.cameras.size()), K = info_.keypoints;
    ovr_.pixels.assign(static_cast<size_t>(C) * K * 2, 0.0);
    ovr_.mask.assign(static_cast<size_t>(C) * K, 0);
    dynamic_.assign(K, 0);
    if (!o.mask.empty()) {
      require(o.mask.size() == ovr_.mask.size() && o.px.size() == ovr_.pixels.size() &&
                  o.dynamic.size() == static_cast<size_t>(K),
              "overrides do not match the policy's cameras x keypoints");
      ovr_.pixels = o.px;
      ovr_.mask = o.mask;
      dynamic_ = o.dynamic;
    }
    any_ = false;
    for (uint8_t m : ovr_.mask) any_ = any_ || m;
    episode_rule_ = rule_;
    templates_.assign(static_cast<size_t>(C) * K * kTrackTemplateMax * kTrackTemplateMax, 0);
    frames_ = 0;
    lost_ = 0;
    noise_px_ = 0;
    fp_.reset();
  }

  void track(const Frame& f) override {
    check(f);
    if (!any_) {
      ++frames_;
      return;
    }
    const int C = static_cast<int>(info_.cameras.size()), K = info_.keypoints, W = info_.width, H = info_.height;
    if (!f.truth_px.empty()) {  // the truth-tracking study: a perfect tracker
      require(f.truth_px.size() == ovr_.pixels.size(), "frame truth does not match the policy's cameras x keypoints");
      for (int i = 0; i < C * K; ++i) {
        if (!ovr_.mask[i] || !dynamic_[i % K]) continue;
        const double u = f.truth_px[2 * i], v = f.truth_px[2 * i + 1];
        if (u >= 0 && v >= 0 && u <= W - 1 && v <= H - 1) {
          ovr_.pixels[2 * i] = u;
          ovr_.pixels[2 * i + 1] = v;
        } else {
          ++lost_;  // outside the image (or behind the camera): hold the last position, as LK would
        }
      }
      ++frames_;
      return;
    }
    for (int c = 0; c < C; ++c) {
      bool dyn_here = false;
      for (int k = 0; k < K; ++k) dyn_here = dyn_here || (ovr_.mask[c * K + k] && dynamic_[k]);
      if (!dyn_here) continue;
      rgb_to_gray(f.rgb[c], W, H, 3 * W, gray_[c].data(), W);
      if (frames_ == 0) {
        tracker_set_reference(&trackers_[c], gray_[c].data(), W);
        for (int k = 0; k < K && episode_rule_.min_ncc_q15 > 0; ++k)
          if (ovr_.mask[c * K + k] && dynamic_[k])
            take_patch(c, {to_q16(ovr_.pixels[2 * (c * K + k)]), to_q16(ovr_.pixels[2 * (c * K + k) + 1])},
                       template_of(c * K + k));
        continue;
      }
      std::vector<TrackPoint> pts(K), next(K);
      std::vector<uint8_t> st(K);
      for (int k = 0; k < K; ++k)
        pts[k] = {to_q16(ovr_.pixels[2 * (c * K + k)]), to_q16(ovr_.pixels[2 * (c * K + k) + 1])};
      require(tracker_track(&trackers_[c], gray_[c].data(), W, pts.data(), next.data(), st.data(), nullptr, K) == kOk,
              "tracker_track failed");
      for (int k = 0; k < K; ++k) {
        const int i = c * K + k;
        if (!ovr_.mask[i] || !dynamic_[k]) continue;
        if (st[k] == kTrackOk && episode_rule_.min_ncc_q15 > 0) {  // the target's template check
          uint8_t now[kTrackTemplateMax * kTrackTemplateMax];
          take_patch(c, next[k], now);
          if (tracker_patch_ncc_q15(template_of(i), now, episode_rule_.template_side) <
              episode_rule_.min_ncc_q15)
            st[k] = kTrackLostOcclusion;
        }
        if (st[k] == kTrackOk) {
          ovr_.pixels[2 * i] = next[k].x / 65536.0;
          ovr_.pixels[2 * i + 1] = next[k].y / 65536.0;
        } else {
          ++lost_;  // keep the last position, or (release) end the override
          if (episode_rule_.release) ovr_.mask[i] = 0, ovr_.pixels[2 * i] = 0, ovr_.pixels[2 * i + 1] = 0;
        }
      }
    }
    ++frames_;
  }

  void observe(const Frame& f) override {
    track(f);
    fp_.observe(to_obs(f), any_ ? &fed() : nullptr);
  }

  StepResult act(const Frame& f, uint64_t seed) override {
    track(f);
    policy::PolicyAction a = fp_.act(to_obs(f), any_ ? &fed() : nullptr, seed);
    StepResult r;
    r.actions = std::move(a.actions);
    r.keypoints_px = std::move(a.keypoints_px);
    r.override_px = any_ ? fed_.pixels : ovr_.pixels;
    r.override_on = ovr_.mask;
    return r;
  }

  std::vector<double> predict_keypoints(const Frame& f) override {
    check(f);
    fp_.reset();
    return fp_.observe(to_obs(f), nullptr);
  }

  int lost_track_frames() const override { return lost_; }
  void set_track_loss(const TrackLoss& rule) override { rule_ = to_target_rule(rule); }
  void set_keypoint_noise(double sigma_px, uint64_t seed) override {
    noise_px_ = sigma_px;
    noise_state_ = seed;
  }

 private:
  // The template-check patch of camera c's grey frame around p (Q16) into `out` (side^2 bytes).
  void take_patch(int c, TrackPoint p, uint8_t* out) const {
    require(tracker_patch_u8(gray_[c].data(), info_.width, info_.height, info_.width, p, episode_rule_.template_side,
                             out) == kOk,
            "tracker_patch_u8 failed");
  }
  // Keypoint i's frame-0 patch, laid out as the target's (kTrackTemplateMax^2 bytes per keypoint).
  uint8_t* template_of(int i) { return templates_.data() + static_cast<size_t>(i) * kTrackTemplateMax * kTrackTemplateMax; }
  // The overrides the model sees: the tracked positions, plus the study noise if set.
  const policy::KeypointOverridePx& fed() {
    fed_ = ovr_;
    if (noise_px_ > 0)
      for (size_t i = 0; i < fed_.mask.size(); ++i)
        if (fed_.mask[i]) {
          fed_.pixels[2 * i] += noise_px_ * gauss();
          fed_.pixels[2 * i + 1] += noise_px_ * gauss();
        }
    return fed_;
  }
  double uniform() {
    uint64_t x = (noise_state_ += 0x9E3779B97F4A7C15ull);
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    x ^= x >> 31;
    return ((x >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  double gauss() {
    const double u1 = uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
  void check(const Frame& f) const {
    require(f.rgb.size() == info_.cameras.size(), "frame has " + std::to_string(f.rgb.size()) +
                                                      " cameras, the policy expects " +
                                                      std::to_string(info_.cameras.size()));
    require(static_cast<int>(f.state.size()) == info_.state_dim, "state size mismatch");
  }
  policy::Observation to_obs(const Frame& f) const {
    policy::Observation o;
    o.images = f.rgb;
    o.state = f.state;
    return o;
  }

  policy::FloatPolicy fp_;
  PolicyInfo info_;
  policy::KeypointOverridePx ovr_, fed_;
  double noise_px_ = 0;
  uint64_t noise_state_ = 0;
  std::vector<uint8_t> dynamic_;
  bool any_ = false;
  int frames_ = 0, lost_ = 0;
  std::vector<Tracker> trackers_;
  std::vector<std::vector<uint8_t>> tracker_mem_, gray_;
  TrackLossRule rule_ = policy_default_track_loss_rule(), episode_rule_ = rule_;
  std::vector<uint8_t> templates_;  // [C*K][kTrackTemplateMax^2] frame-0 patches of the template check
};

}  // namespace

std::unique_ptr<EvalPolicy> load_float_policy(const std::string& path, const FloatSampling& sampling) {
  return std::make_unique<FloatEvalPolicy>(path, sampling);
}

std::unique_ptr<EvalPolicy> load_policy(const std::string& path, const FloatSampling& sampling) {
  std::error_code ec;
  require(std::filesystem::is_regular_file(path, ec), "policy file not found: " + path);
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".dpga") {
    require(sampling.is_default(), "sampler options apply to float checkpoints only: " + path +
                                       " runs the DDIM coefficients stored in the blob");
    return load_target_policy(path);
  }
  return load_float_policy(path, sampling);
}

}  // namespace dpga::eval
