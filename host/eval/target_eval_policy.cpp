// EvalPolicy over a `.dpga` blob run through the target library (built for the host): the same
// model_init / policy_reset / policy_step code that is cross-compiled for the controller board.
#include <cmath>
#include <cstring>

#include "dpga/dpga.h"
#include "eval/eval_policy.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace dpga::eval {
namespace {

int32_t to_q16(double v) { return static_cast<int32_t>(std::lround(v * 65536.0)); }

const char* variant_of(int32_t v) {
  switch (v) {
    case fmt::kVariantDefault: return "default";
    case fmt::kVariantCoord: return "coord";
    case fmt::kVariantNoRouting: return "no-routing";
    case fmt::kVariantNoAttnSup: return "no-attn-sup";
    case fmt::kVariantDp: return "dp";
    case fmt::kVariantMopBox: return "mop-box";
    case fmt::kVariantMopPoint: return "mop-point";
  }
  return "unknown";
}

// 16-byte aligned byte storage (the blob and the arena must be aligned).
struct Aligned {
  std::vector<uint8_t> raw;
  uint8_t* p = nullptr;
  void resize(size_t n) {
    raw.assign(n + 16, 0);
    p = raw.data() + ((16 - reinterpret_cast<uintptr_t>(raw.data()) % 16) % 16);
  }
};

class TargetEvalPolicy : public EvalPolicy {
 public:
  explicit TargetEvalPolicy(const std::string& path) {
    const std::vector<uint8_t> bytes = read_file_bytes(path);
    blob_.resize(bytes.size());
    std::memcpy(blob_.p, bytes.data(), bytes.size());
    const size_t arena = model_arena_size(blob_.p, bytes.size());
    require(arena > 0, path + ": not a .dpga model (bad magic or truncated)");
    arena_.resize(arena);
    Status s = model_init(&model_, blob_.p, bytes.size(), arena_.p, arena);
    require(s == kOk, path + ": model rejected by the target loader: " + status_name(s));
    trk_.resize(policy_tracker_buffer_size(&model_));
    s = policy_init(&policy_, &model_, trk_.p, trk_.raw.size() - 16);
    require(s == kOk, path + ": policy_init failed: " + status_name(s));
    const fmt::Dims& d = model_.dims;
    info_.path = path;
    info_.kind = "target";
    info_.variant = variant_of(d.variant);
    // A NUL-padded name field of the header (at most `bytes` characters).
    auto header_name = [this](uint32_t offset, size_t bytes) {
      const char* f = reinterpret_cast<const char*>(blob_.p + offset);
      return std::string(f, strnlen(f, bytes));
    };
    info_.task = header_name(fmt::off::kTaskName, fmt::kTaskNameBytes);
    if (info_.task == "random") info_.task = "";
    // The cameras the model was quantized for (header, docs/model-format.md); a blob without any
    // names (random test models) takes front/left/right in order, a partly named one is refused.
    static const char* kNames[] = {"front", "left", "right", "cam3"};
    int named = 0;
    for (int c = 0; c < d.cameras; ++c) {
      info_.cameras.push_back(header_name(fmt::off::kCameraNames + 16 * c, 16));
      named += !info_.cameras.back().empty();
    }
    for (int c = 0; c < d.cameras && named == 0; ++c) info_.cameras[c] = kNames[c];
    for (int c = 0; c < d.cameras; ++c) {
      require(!info_.cameras[c].empty(), path + ": camera " + std::to_string(c) + " has no name in the model header");
      for (int e = 0; e < c; ++e)
        require(info_.cameras[e] != info_.cameras[c], path + ": camera '" + info_.cameras[c] + "' named twice in the model header");
    }
    info_.width = d.image_width;
    info_.height = d.image_height;
    info_.keypoints = d.keypoints;
    info_.obs_horizon = d.obs_horizon;
    info_.action_horizon = d.action_horizon;
    info_.action_execute = d.action_execute;
    info_.state_dim = d.state_dim;
    info_.action_dim = d.action_dim;
    // dp: no keypoints, no prompts; mop-*: the overrides are the prompts the target draws as markers.
    info_.predicts_keypoints = !fmt::is_global_family(d.variant);
    info_.uses_overrides = d.variant != fmt::kVariantDp;
    actions_.resize(static_cast<size_t>(d.action_horizon) * d.action_dim);
    kp_.resize(static_cast<size_t>(d.cameras) * d.keypoints * 2);
    tracked_.resize(static_cast<size_t>(d.cameras) * d.keypoints);
    status_.resize(tracked_.size());
  }

  const PolicyInfo& info() const override { return info_; }

  void reset(const Overrides& o) override {
    const int C = static_cast<int>(info_.cameras.size()), K = info_.keypoints;
    std::vector<KeypointOverride> list;
    if (!o.mask.empty()) {
      require(o.mask.size() == static_cast<size_t>(C * K) && o.px.size() == static_cast<size_t>(C * K * 2),
              "overrides do not match the policy's cameras x keypoints");
      for (int c = 0; c < C; ++c)
        for (int k = 0; k < K; ++k)
          if (o.mask[c * K + k])
            list.push_back({c, k, {to_q16(o.px[2 * (c * K + k)]), to_q16(o.px[2 * (c * K + k) + 1])}});
    }
    const Status r = policy_set_track_loss_rule(&policy_, rule_);
    require(r == kOk, std::string("policy_set_track_loss_rule: ") + status_name(r));
    const Status s = policy_reset(&policy_, list.data(), static_cast<int32_t>(list.size()));
    require(s == kOk, std::string("policy_reset: ") + status_name(s));
    lost_ = 0;
  }

  // Frames between policy calls go through policy_track (the tracker only), the history frame
  // through policy_observe (tracker + encoder), exactly as a controller's loop would.
  void track(const Frame& f) override {
    check(f);
    const Status s = policy_track(&policy_, f.rgb.data(), tracked_.data(), status_.data());
    require(s == kOk, std::string("policy_track: ") + status_name(s));
    count_lost();
  }

  void observe(const Frame& f) override { step(f, 0, false); }

  StepResult act(const Frame& f, uint64_t seed) override {
    step(f, seed);
    const int C = static_cast<int>(info_.cameras.size()), K = info_.keypoints;
    StepResult r;
    r.actions.resize(actions_.size());
    for (size_t i = 0; i < actions_.size(); ++i) r.actions[i] = actions_[i] / 65536.0;
    if (info_.predicts_keypoints) {
      r.keypoints_px.resize(kp_.size());
      for (size_t i = 0; i < kp_.size(); ++i) r.keypoints_px[i] = kp_[i] / 65536.0;
    }
    r.override_px.assign(static_cast<size_t>(C * K * 2), 0.0);
    r.override_on.assign(static_cast<size_t>(C * K), 0);
    for (int i = 0; i < C * K; ++i) {
      r.override_on[i] = policy_.overridden[i / K][i % K] ? 1 : 0;
      r.override_px[2 * i] = tracked_[i].x / 65536.0;
      r.override_px[2 * i + 1] = tracked_[i].y / 65536.0;
    }
    return r;
  }

  std::vector<double> predict_keypoints(const Frame& f) override {
    reset(Overrides{});
    step(f, 0);
    if (!info_.predicts_keypoints) return {};
    std::vector<double> r(kp_.size());
    for (size_t i = 0; i < kp_.size(); ++i) r[i] = kp_[i] / 65536.0;
    return r;
  }

  int lost_track_frames() const override { return lost_; }
  void set_track_loss(const TrackLoss& rule) override { rule_ = to_target_rule(rule); }
  void set_keypoint_noise(double sigma_px, uint64_t) override {
    require(sigma_px == 0, "--track-noise is not supported for .dpga models (the target keeps its overrides)");
  }

 private:
  void check(const Frame& f) const {
    require(f.rgb.size() == info_.cameras.size(), "frame has " + std::to_string(f.rgb.size()) +
                                                      " cameras, the model expects " +
                                                      std::to_string(info_.cameras.size()));
    require(static_cast<int>(f.state.size()) == info_.state_dim, "state size mismatch");
    require(f.truth_px.empty(), "--track truth is not supported for .dpga models (the target tracks its overrides)");
  }
  // One keypoint-frame per overridden dynamic keypoint whose track failed on this frame.
  void count_lost() {
    const int C = static_cast<int>(info_.cameras.size()), K = info_.keypoints;
    int total = 0;
    for (int i = 0; i < C * K; ++i) total += policy_.lost_count[i / K][i % K];
    lost_ = total;
  }
  void step(const Frame& f, uint64_t seed, bool sample = true) {
    check(f);
    std::vector<int32_t> state(f.state.size());
    for (size_t i = 0; i < state.size(); ++i) state[i] = to_q16(f.state[i]);
    PolicyInput in{f.rgb.data(), state.data(), seed};
    PolicyOutput out{};
    out.actions = actions_.data();
    out.keypoints_px = kp_.data();
    out.tracked_px = tracked_.data();
    out.track_status = status_.data();
    const Status s = sample ? policy_step(&policy_, in, &out) : policy_observe(&policy_, in, &out);
    require(s == kOk, std::string(sample ? "policy_step: " : "policy_observe: ") + status_name(s));
    count_lost();
  }

  Aligned blob_, arena_, trk_;
  Model model_{};
  Policy policy_{};
  PolicyInfo info_;
  std::vector<int32_t> actions_, kp_;
  std::vector<TrackPoint> tracked_;
  std::vector<uint8_t> status_;
  int lost_ = 0;
  TrackLossRule rule_ = policy_default_track_loss_rule();
};

}  // namespace

TrackLossRule to_target_rule(const TrackLoss& r) {
  require(r.template_side >= 3 && r.template_side <= kTrackTemplateMax && r.template_side % 2 == 1,
          "--track-template must be odd, 3.." + std::to_string(kTrackTemplateMax) + " (got " +
              std::to_string(r.template_side) + ")");
  require(r.min_ncc >= 0 && r.min_ncc <= 1, "--track-min-ncc must be in [0, 1]");
  return TrackLossRule{r.release ? 1 : 0, r.template_side, static_cast<int32_t>(std::lround(r.min_ncc * 32768))};
}

std::unique_ptr<EvalPolicy> load_target_policy(const std::string& path) {
  return std::make_unique<TargetEvalPolicy>(path);
}

}  // namespace dpga::eval
