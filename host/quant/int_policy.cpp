#include "quant/int_policy.h"

#include <algorithm>
#include <cstring>

#include "policy/markers.h"
#include "util/error.h"

namespace dpga::quant {

IntPolicy::IntPolicy(const QuantizedModel& m) : m_(m), ref_(m) {
  const fmt::Dims& d = m.dims;
  const IntTrackerConfig cfg = int_tracker_default_config(d.image_width, d.image_height);
  for (int c = 0; c < d.cameras; ++c) trackers_.emplace_back(cfg);
  reset({});
}

bool IntPolicy::dynamic(int c, int k) const {
  const size_t i = static_cast<size_t>(c) * m_.dims.keypoints + k;
  return i < m_.keypoint_dynamic.size() && m_.keypoint_dynamic[i] != 0;
}

void IntPolicy::set_track_loss_rule(const IntTrackLossRule& rule) {
  require(rule.release == 0 || rule.release == 1, "int policy: release must be 0 or 1");
  require(rule.template_side >= 3 && rule.template_side <= 15 && rule.template_side % 2 == 1,
          "int policy: template side must be odd, 3..15");
  require(rule.min_ncc_q15 >= 0 && rule.min_ncc_q15 <= 32768, "int policy: min NCC must be in 0..32768 (Q15)");
  next_rule_ = rule;
}

void IntPolicy::reset(const std::vector<IntClick>& clicks) {
  const fmt::Dims& d = m_.dims;
  const size_t CK = static_cast<size_t>(d.cameras) * d.keypoints;
  rule_ = next_rule_;
  templates_.assign(CK, {});
  overridden_.assign(CK, 0);
  override_px_.assign(2 * CK, 0);
  status_.assign(CK, 0);
  lost_.assign(CK, 0);
  history_.clear();
  tracked_frames_ = 0;
  const int32_t wmax = (d.image_width - 1) * 65536, hmax = (d.image_height - 1) * 65536;
  require(d.variant != fmt::kVariantDp || clicks.empty(), "int policy: a dp model takes no keypoint prompts");
  for (const IntClick& c : clicks) {
    require(c.camera >= 0 && c.camera < d.cameras && c.keypoint >= 0 && c.keypoint < d.keypoints,
            "int policy: click for a camera / keypoint the model does not have");
    const size_t i = static_cast<size_t>(c.camera) * d.keypoints + c.keypoint;
    overridden_[i] = 1;
    override_px_[2 * i] = std::clamp(c.x_q16, 0, wmax);  // saturate to the border pixel
    override_px_[2 * i + 1] = std::clamp(c.y_q16, 0, hmax);
  }
}

// Overridden dynamic keypoints follow the frame; a lost one (LK or template check) keeps its
// last position, or with a releasing rule stops being overridden.
void IntPolicy::track_frame(const std::vector<const uint8_t*>& rgb) {
  const fmt::Dims& d = m_.dims;
  const int K = d.keypoints, W = d.image_width, H = d.image_height;
  require(static_cast<int>(rgb.size()) == d.cameras, "int policy: one image per camera expected");
  for (int c = 0; c < d.cameras; ++c) {
    bool any = false;
    for (int k = 0; k < K; ++k) any = any || (overridden_[c * K + k] && dynamic(c, k));
    if (!any) continue;
    const std::vector<uint8_t> gray = rgb_to_gray_ref(rgb[c], W, H);
    if (tracked_frames_ == 0) {
      trackers_[c].set_reference(gray.data());
      for (int k = 0; k < K && rule_.min_ncc_q15 > 0; ++k) {
        const size_t i = static_cast<size_t>(c) * K + k;
        if (overridden_[i] && dynamic(c, k))
          templates_[i] = template_patch_ref(gray.data(), W, H, override_px_[2 * i], override_px_[2 * i + 1],
                                             rule_.template_side);
      }
      continue;
    }
    std::vector<std::pair<int32_t, int32_t>> prev(K);
    for (int k = 0; k < K; ++k) prev[k] = {override_px_[2 * (c * K + k)], override_px_[2 * (c * K + k) + 1]};
    const std::vector<IntTracker::Result> r = trackers_[c].track(gray.data(), prev);
    for (int k = 0; k < K; ++k) {
      const size_t i = static_cast<size_t>(c) * K + k;
      if (!overridden_[i] || !dynamic(c, k)) continue;
      uint8_t status = r[k].status;
      if (status == IntTracker::kOk && rule_.min_ncc_q15 > 0) {
        const std::vector<uint8_t> now = template_patch_ref(gray.data(), W, H, r[k].x_q16, r[k].y_q16, rule_.template_side);
        if (patch_ncc_q15_ref(templates_[i], now) < rule_.min_ncc_q15) status = IntTracker::kLostOcclusion;
      }
      status_[i] = status;
      if (status == IntTracker::kOk) {
        override_px_[2 * i] = r[k].x_q16;
        override_px_[2 * i + 1] = r[k].y_q16;
      } else {
        ++lost_[i];
        if (rule_.release) overridden_[i] = 0, override_px_[2 * i] = 0, override_px_[2 * i + 1] = 0;
      }
    }
  }
  ++tracked_frames_;
}

void IntPolicy::encode(const std::vector<const uint8_t*>& rgb, const int32_t* state_q16, IntStepTrace* t) {
  const fmt::Dims& d = m_.dims;
  const int K = d.keypoints, E = d.d_model;
  const size_t image_bytes = static_cast<size_t>(d.image_width) * d.image_height * 3;
  std::vector<uint8_t> frame(image_bytes * d.cameras);
  for (int c = 0; c < d.cameras; ++c) std::memcpy(frame.data() + c * image_bytes, rgb[c], image_bytes);
  if (fmt::draws_markers(d.variant)) {
    // MOP: the prompt keypoints at their tracked positions, drawn by the host's marker code.
    const policy::MarkerKind kind =
        d.variant == fmt::kVariantMopBox ? policy::MarkerKind::kBox : policy::MarkerKind::kPoint;
    std::vector<double> px(static_cast<size_t>(2) * K);
    for (int c = 0; c < d.cameras; ++c) {
      for (int i = 0; i < 2 * K; ++i) px[i] = override_px_[static_cast<size_t>(c) * K * 2 + i] / 65536.0;
      policy::draw_markers_hwc(frame.data() + c * image_bytes, d.image_width, d.image_height, px.data(),
                               overridden_.data() + static_cast<size_t>(c) * K, K, kind,
                               policy::default_marker_style(d.image_width));
    }
  }
  Encoded e;
  e.frame = ref_.encode_frame(frame.data());
  e.state.assign(state_q16, state_q16 + d.state_dim);
  e.overrides.mask = overridden_;
  e.overrides.unit_q16.assign(override_px_.size(), 0);
  for (size_t i = 0; i < overridden_.size(); ++i)
    if (overridden_[i]) {
      e.overrides.unit_q16[2 * i] = pixel_to_unit_q16(override_px_[2 * i], d.image_width);
      e.overrides.unit_q16[2 * i + 1] = pixel_to_unit_q16(override_px_[2 * i + 1], d.image_height);
    }
  for (int c = 0; c < d.cameras && fmt::is_global_family(d.variant); ++c)  // g [E], no keypoints
    t->features.insert(t->features.end(), e.frame.cameras[c].features.begin(), e.frame.cameras[c].features.end());
  for (int c = 0; c < d.cameras && !fmt::is_global_family(d.variant); ++c) {
    const CameraTrace& ct = e.frame.cameras[c];
    t->features.insert(t->features.end(), ct.features.begin(), ct.features.begin() + static_cast<size_t>(K) * E);
    for (int k = 0; k < 2 * K; ++k) {
      t->keypoints_unit.push_back(ct.keypoints_q16[k]);
      t->keypoints_px.push_back(unit_to_pixel_q16(ct.keypoints_q16[k], k % 2 == 0 ? d.image_width : d.image_height));
    }
  }
  if (history_.empty())  // the first frame after a reset fills the whole horizon
    for (int o = 0; o + 1 < d.obs_horizon; ++o) history_.push_back(e);
  history_.push_back(std::move(e));
  while (static_cast<int>(history_.size()) > d.obs_horizon) history_.pop_front();
}

void IntPolicy::report(IntStepTrace* t) const {
  t->tracked_px.assign(override_px_.size(), 0);
  for (size_t i = 0; i < overridden_.size(); ++i)
    if (overridden_[i]) t->tracked_px[2 * i] = override_px_[2 * i], t->tracked_px[2 * i + 1] = override_px_[2 * i + 1];
  t->track_status = status_;
  t->lost_count = lost_;
}

IntStepTrace IntPolicy::track(const std::vector<const uint8_t*>& rgb) {
  IntStepTrace t;
  track_frame(rgb);
  report(&t);
  return t;
}

IntStepTrace IntPolicy::observe(const std::vector<const uint8_t*>& rgb, const int32_t* state_q16) {
  IntStepTrace t;
  track_frame(rgb);
  encode(rgb, state_q16, &t);
  report(&t);
  return t;
}

IntStepTrace IntPolicy::step(const std::vector<const uint8_t*>& rgb, const int32_t* state_q16, uint64_t seed) {
  IntStepTrace t = observe(rgb, state_q16);
  const fmt::Dims& d = m_.dims;
  std::vector<FrameTrace> frames;
  std::vector<int32_t> states;
  std::vector<KeypointOverride> ov;
  for (const Encoded& e : history_) {
    frames.push_back(e.frame);
    states.insert(states.end(), e.state.begin(), e.state.end());
    ov.push_back(e.overrides);
  }
  require(static_cast<int>(frames.size()) == d.obs_horizon, "int policy: history shorter than the horizon");
  t.mish_cond = ref_.condition(frames.data(), states.data(), ov.data(), nullptr);
  t.sample = ref_.sample(t.mish_cond, seed);
  return t;
}

}  // namespace dpga::quant
