// The policy step: tracker on the incoming frame (overridden dynamic keypoints) -> encoder -> override
// merge -> conditioning (docs/model-format.md 3.2) -> FiLM accumulators -> DDIM -> actions.
#include <string.h>

#include "dpga/dpga.h"
#include "dpga_shared/fixed_point.h"
#include "model_internal.h"

namespace dpga {

int32_t pixel_to_unit_q16(int32_t px_q16, int32_t size) {
  const int64_t d = size - 1;
  if (d <= 0) return 0;
  int64_t px = px_q16;
  if (px < 0) px = 0;
  if (px > d * 65536) px = d * 65536;
  const int64_t n = 2 * px;  // div_round(n, d), n >= 0: ties away from zero = up
  return static_cast<int32_t>((2 * n + d) / (2 * d) - 65536);
}

int32_t unit_to_pixel_q16(int32_t unit_q16, int32_t size) {
  return fx::saturate_to_int32(fx::rounding_divide_by_pot64((int64_t(unit_q16) + 65536) * (size - 1), 1));
}

namespace {

bool model_ready(const Model* m) { return m != nullptr && m->magic == detail::kModelMagic; }

size_t tracker_bytes(const fmt::Dims& d) {
  const TrackerConfig cfg = tracker_default_config(d.image_width, d.image_height);
  return (tracker_state_size(cfg) + 15u) & ~size_t(15);
}

// The conditioning segment of the newest observation (camera encodings already in the arena's
// features slot To - 1) plus its state.
void build_segment(const Model& m, const Policy& pol, const int32_t* state) {
  const fmt::Dims& d = m.dims;
  const detail::ArenaPlan plan = detail::plan_of(m);
  const int32_t E = d.d_model, K = d.keypoints, zw = d.z_width(), seg = d.cond_step_width();
  int8_t* mg = detail::arena_i8(m, plan.cond) + (d.obs_horizon - 1) * seg;
  uint8_t* slots = m.arena + plan.features + uint32_t((d.obs_horizon - 1) * d.cameras * K) * uint32_t(E + 8);
  const int32_t vectors = d.cond_vectors();
  if (fmt::is_global_family(d.variant)) {  // one global feature per camera, in slot (c, 0)
    for (int32_t c = 0; c < d.cameras; ++c) {
      const int8_t* g = reinterpret_cast<const int8_t*>(slots + uint32_t(c * K) * uint32_t(E + 8));
      kernels::lut_s8(g, E, detail::sec_i8(m, uint32_t(1 + c), fmt::enc::after_backbone(d) + fmt::enc::kGlobalMish,
                                           fmt::kTable),
                      mg + c * E);
    }
  }
  for (int32_t c = 0; c < d.cameras && !fmt::is_global_family(d.variant); ++c) {
    const uint32_t comp = uint32_t(1 + c), ab = fmt::enc::after_backbone(d);
    for (int32_t k = 0; k < K; ++k) {
      uint8_t* slot = slots + uint32_t(c * K + k) * uint32_t(E + 8);
      const int8_t* f = reinterpret_cast<const int8_t*>(slot);
      int32_t p[2];
      memcpy(p, slot + E, 8);
      const bool ov = pol.overridden[c][k] != 0;
      int32_t pov[2] = {0, 0};
      if (ov) {
        pov[0] = pixel_to_unit_q16(pol.override_px[c][k].x, d.image_width);
        pov[1] = pixel_to_unit_q16(pol.override_px[c][k].y, d.image_height);
      }
      int8_t* out = mg + (c * K + k) * zw;
      if (d.variant != fmt::kVariantCoord) {
        int8_t z[512];
        const int8_t* src = f;
        if (ov) {
          const int32_t zp = detail::sec_i32(m, comp, ab + fmt::enc::kOverride, fmt::kParams)[0];
          kernels::override_s8(pov, detail::sec_i32(m, comp, ab + fmt::enc::kOverride, fmt::kWeights),
                               detail::sec_i32(m, comp, ab + fmt::enc::kOverride, fmt::kBias), 2, E, zp, z);
          src = z;
        }
        kernels::lut_s8(src, E, detail::sec_i8(m, comp, ab + fmt::enc::kFeatureMish, fmt::kTable), out);
      } else {
        const int32_t* cp = detail::sec_i32(m, fmt::kGlobal, fmt::glob::kCoordCond, fmt::kParams);
        int8_t q[2];
        kernels::convert_q16_s8(ov ? pov : p, 2, cp[0], cp[1], cp[2], q);
        kernels::lut_s8(q, 2, detail::sec_i8(m, fmt::kGlobal, fmt::glob::kCoordCond, fmt::kTable), out);
      }
    }
  }
  const int32_t* mid = detail::sec_i32(m, fmt::kGlobal, fmt::glob::kNormalizer, fmt::kConst);
  const int32_t* inv = detail::sec_i32(m, fmt::kGlobal, fmt::glob::kNormalizer, fmt::kExtra);
  const int32_t* sp = detail::sec_i32(m, fmt::kGlobal, fmt::glob::kStateCond, fmt::kParams);
  const int8_t* st = detail::sec_i8(m, fmt::kGlobal, fmt::glob::kStateCond, fmt::kTable);
  for (int32_t i = 0; i < d.state_dim; ++i) {
    int32_t n;
    int8_t q;
    kernels::normalize_q16(state + i, mid + i, inv + i, 1, &n);
    kernels::convert_q16_s8(&n, 1, sp[0], sp[1], sp[2], &q);
    kernels::lut_s8(&q, 1, st, mg + d.cameras * vectors * zw + i);
  }
}

}  // namespace

size_t policy_tracker_buffer_size(const Model* model) {
  if (!model_ready(model)) return 0;
  const fmt::Dims& d = model->dims;
  const size_t templates = size_t(d.keypoints) * size_t(kTrackTemplateMax * kTrackTemplateMax);
  return size_t(d.cameras) * (tracker_bytes(d) + size_t(d.image_width) * size_t(d.image_height) + templates);
}

TrackLossRule policy_default_track_loss_rule() { return TrackLossRule{0, 11, 0}; }

Status policy_set_track_loss_rule(Policy* policy, const TrackLossRule& rule) {
  if (policy == nullptr) return kErrNullPointer;
  if (policy->magic != detail::kPolicyMagic) return kErrNotInitialized;
  if ((rule.release != 0 && rule.release != 1) || rule.template_side < 3 ||
      rule.template_side > kTrackTemplateMax || rule.template_side % 2 == 0 || rule.min_ncc_q15 < 0 ||
      rule.min_ncc_q15 > 32768)
    return kErrInvalidArgument;
  policy->loss_rule = rule;
  return kOk;
}

Status policy_init(Policy* policy, const Model* model, void* buffer, size_t size) {
  if (policy == nullptr || model == nullptr || buffer == nullptr) return kErrNullPointer;
  policy->magic = 0;
  if (!model_ready(model)) return kErrNotInitialized;
  if (size < policy_tracker_buffer_size(model)) return kErrBufferTooSmall;
  const fmt::Dims& d = model->dims;
  const TrackerConfig cfg = tracker_default_config(d.image_width, d.image_height);
  uint8_t* b = static_cast<uint8_t*>(buffer);
  for (int32_t c = 0; c < d.cameras; ++c) {
    const Status s = tracker_init(&policy->trackers[c], cfg, b, tracker_bytes(d));
    if (s != kOk) return s;
    b += tracker_bytes(d);
    policy->gray[c] = b;
    b += size_t(d.image_width) * size_t(d.image_height);
    policy->templates[c] = b;
    b += size_t(d.keypoints) * size_t(kTrackTemplateMax * kTrackTemplateMax);
  }
  policy->loss_rule = policy_default_track_loss_rule();
  policy->model = model;
  policy->magic = detail::kPolicyMagic;
  return policy_reset(policy, nullptr, 0);
}

Status policy_reset(Policy* policy, const KeypointOverride* overrides, int32_t count) {
  if (policy == nullptr) return kErrNullPointer;
  if (policy->magic != detail::kPolicyMagic || !model_ready(policy->model)) return kErrNotInitialized;
  if (count < 0 || (count > 0 && overrides == nullptr)) return kErrInvalidArgument;
  const fmt::Dims& d = policy->model->dims;
  if (d.variant == fmt::kVariantDp && count > 0) return kErrInvalidArgument;  // dp has no prompt
  for (int32_t i = 0; i < count; ++i)
    if (overrides[i].camera < 0 || overrides[i].camera >= d.cameras || overrides[i].keypoint < 0 ||
        overrides[i].keypoint >= d.keypoints)
      return kErrInvalidArgument;
  memset(policy->overridden, 0, sizeof policy->overridden);
  memset(policy->override_px, 0, sizeof policy->override_px);
  memset(policy->track_status, 0, sizeof policy->track_status);
  memset(policy->lost_count, 0, sizeof policy->lost_count);
  const int32_t wmax = (d.image_width - 1) * 65536, hmax = (d.image_height - 1) * 65536;
  for (int32_t i = 0; i < count; ++i) {
    const KeypointOverride& o = overrides[i];
    TrackPoint p = o.px;  // saturate to the border pixel
    p.x = p.x < 0 ? 0 : p.x > wmax ? wmax : p.x;
    p.y = p.y < 0 ? 0 : p.y > hmax ? hmax : p.y;
    policy->overridden[o.camera][o.keypoint] = 1;
    policy->override_px[o.camera][o.keypoint] = p;
  }
  policy->episode_rule = policy->loss_rule;
  policy->frames = 0;
  policy->tracked_frames = 0;
  return kOk;
}

namespace {

Status check_frame(const Policy* policy, const uint8_t* const* rgb) {
  if (policy == nullptr || rgb == nullptr) return kErrNullPointer;
  if (policy->magic != detail::kPolicyMagic || !model_ready(policy->model)) return kErrNotInitialized;
  for (int32_t c = 0; c < policy->model->dims.cameras; ++c)
    if (rgb[c] == nullptr) return kErrNullPointer;
  return kOk;
}

// Overridden dynamic keypoints follow the incoming frame; static ones stay where they were
// clicked. The first frame after a reset only sets the reference (and takes the templates of
// the episode's template check). A lost track (LK or template check) keeps the override at its
// last tracked position (the status says so) and is tracked on from there, or, by a releasing
// rule, ends the override (fixed-point.md 6.1).
Status track_frame(Policy* policy, const uint8_t* const* rgb) {
  const Model& m = *policy->model;
  const fmt::Dims& d = m.dims;
  const int32_t W = d.image_width, H = d.image_height, K = d.keypoints;
  const uint8_t* dyn = m.blob + fmt::off::kKeypointDynamic;
  const TrackLossRule& rule = policy->episode_rule;
  const int32_t side = rule.template_side, patch_bytes = kTrackTemplateMax * kTrackTemplateMax;
  for (int32_t c = 0; c < d.cameras; ++c) {
    bool any = false;
    for (int32_t k = 0; k < K; ++k) any = any || (policy->overridden[c][k] && dyn[4 * c + k]);
    if (!any) continue;
    rgb_to_gray(rgb[c], W, H, 3 * W, policy->gray[c], W);
    if (policy->tracked_frames == 0) {
      tracker_set_reference(&policy->trackers[c], policy->gray[c], W);
      for (int32_t k = 0; k < K && rule.min_ncc_q15 > 0; ++k)
        if (policy->overridden[c][k] && dyn[4 * c + k])
          tracker_patch_u8(policy->gray[c], W, H, W, policy->override_px[c][k], side,
                           policy->templates[c] + k * patch_bytes);
      continue;
    }
    TrackPoint pts[fmt::kMaxKeypoints];
    uint8_t st[fmt::kMaxKeypoints];
    for (int32_t k = 0; k < K; ++k) pts[k] = policy->override_px[c][k];
    const Status s = tracker_track(&policy->trackers[c], policy->gray[c], W, pts, pts, st, nullptr, K);
    if (s != kOk) return s;
    for (int32_t k = 0; k < K; ++k) {
      if (!policy->overridden[c][k] || !dyn[4 * c + k]) continue;
      if (st[k] == kTrackOk && rule.min_ncc_q15 > 0) {
        uint8_t patch[kTrackTemplateMax * kTrackTemplateMax];
        tracker_patch_u8(policy->gray[c], W, H, W, pts[k], side, patch);
        if (tracker_patch_ncc_q15(policy->templates[c] + k * patch_bytes, patch, side) < rule.min_ncc_q15)
          st[k] = kTrackLostOcclusion;
      }
      policy->track_status[c][k] = st[k];
      if (st[k] == kTrackOk) {
        policy->override_px[c][k] = pts[k];
        continue;
      }
      ++policy->lost_count[c][k];
      if (rule.release) {  // the prediction path from this frame on
        policy->overridden[c][k] = 0;
        policy->override_px[c][k] = TrackPoint{0, 0};
      }
    }
  }
  ++policy->tracked_frames;
  return kOk;
}

// Encoder per camera into the newest features slot (older slots shift down by one), then the
// override merge and the conditioning segment of this frame; at reset the first frame fills the
// whole horizon.
void encode_frame(Policy* policy, const PolicyInput& input, PolicyOutput* output) {
  const Model& m = *policy->model;
  const fmt::Dims& d = m.dims;
  const detail::ArenaPlan plan = detail::plan_of(m);
  const int32_t W = d.image_width, H = d.image_height, K = d.keypoints, E = d.d_model;
  const uint32_t slot_bytes = uint32_t(E + 8), frame_bytes = uint32_t(d.cameras * K) * slot_bytes;
  uint8_t* slots = m.arena + plan.features;
  const int32_t seg = d.cond_step_width();
  int8_t* mg = detail::arena_i8(m, plan.cond);
  if (d.obs_horizon > 1) {
    memmove(slots, slots + frame_bytes, size_t(d.obs_horizon - 1) * frame_bytes);
    memmove(mg, mg + seg, size_t((d.obs_horizon - 1) * seg));
  }
  uint8_t* newest = slots + uint32_t(d.obs_horizon - 1) * frame_bytes;
  for (int32_t c = 0; c < d.cameras; ++c) {
    if (fmt::is_global_family(d.variant)) {
      int8_t* g = reinterpret_cast<int8_t*>(newest + uint32_t(c * K) * slot_bytes);
      detail::encode_camera_global(m, c, input.rgb[c], policy->override_px[c], policy->overridden[c], g);
      if (output != nullptr && output->features) memcpy(output->features + c * E, g, size_t(E));
      continue;
    }
    int8_t f[fmt::kMaxKeypoints * 512];
    int32_t p[fmt::kMaxKeypoints * 2];
    detail::encode_camera(m, c, input.rgb[c], f, p);
    for (int32_t k = 0; k < K; ++k) {
      uint8_t* slot = newest + uint32_t(c * K + k) * slot_bytes;
      memcpy(slot, f + k * E, size_t(E));
      memcpy(slot + E, p + 2 * k, 8);
      if (output == nullptr) continue;
      if (output->features) memcpy(output->features + (c * K + k) * E, f + k * E, size_t(E));
      const int32_t i = 2 * (c * K + k);
      if (output->keypoints_unit) {
        output->keypoints_unit[i] = p[2 * k];
        output->keypoints_unit[i + 1] = p[2 * k + 1];
      }
      if (output->keypoints_px) {
        output->keypoints_px[i] = unit_to_pixel_q16(p[2 * k], W);
        output->keypoints_px[i + 1] = unit_to_pixel_q16(p[2 * k + 1], H);
      }
    }
  }
  build_segment(m, *policy, input.state);
  if (policy->frames == 0)
    for (int32_t o = 0; o + 1 < d.obs_horizon; ++o) {
      memcpy(mg + o * seg, mg + (d.obs_horizon - 1) * seg, size_t(seg));
      memcpy(slots + uint32_t(o) * frame_bytes, newest, frame_bytes);
    }
  ++policy->frames;
}

void report_tracks(const Policy& policy, TrackPoint* tracked_px, uint8_t* track_status) {
  const fmt::Dims& d = policy.model->dims;
  for (int32_t c = 0; c < d.cameras; ++c)
    for (int32_t k = 0; k < d.keypoints; ++k) {
      const int32_t i = c * d.keypoints + k;
      if (tracked_px) tracked_px[i] = policy.overridden[c][k] ? policy.override_px[c][k] : TrackPoint{0, 0};
      if (track_status) track_status[i] = policy.track_status[c][k];
    }
}

}  // namespace

Status policy_track(Policy* policy, const uint8_t* const* rgb, TrackPoint* tracked_px, uint8_t* track_status) {
  const Status s = check_frame(policy, rgb);
  if (s != kOk) return s;
  const Status t = track_frame(policy, rgb);
  if (t != kOk) return t;
  report_tracks(*policy, tracked_px, track_status);
  return kOk;
}

Status policy_observe(Policy* policy, const PolicyInput& input, PolicyOutput* output) {
  const Status s = check_frame(policy, input.rgb);
  if (s != kOk) return s;
  if (input.state == nullptr) return kErrNullPointer;
  const Status t = track_frame(policy, input.rgb);
  if (t != kOk) return t;
  encode_frame(policy, input, output);
  if (output) report_tracks(*policy, output->tracked_px, output->track_status);
  return kOk;
}

Status policy_step(Policy* policy, const PolicyInput& input, PolicyOutput* output) {
  if (output == nullptr || output->actions == nullptr) return kErrNullPointer;
  const Status s = policy_observe(policy, input, output);
  if (s != kOk) return s;
  const Model& m = *policy->model;
  const fmt::Dims& d = m.dims;
  const detail::ArenaPlan plan = detail::plan_of(m);
  detail::film_accumulate(m);
  detail::ddim_sample(m, input.seed, output->eps_trace);
  const int16_t* x = detail::arena_i16(m, plan.x);
  kernels::actions_q16(x, d.action_horizon, d.action_dim,
                       detail::sec_i32(m, fmt::kGlobal, fmt::glob::kNormalizer, fmt::kExtra2),
                       detail::sec_i32(m, fmt::kGlobal, fmt::glob::kNormalizer, fmt::kExtra3), output->actions);
  if (output->sample) memcpy(output->sample, x, sizeof(int16_t) * size_t(d.action_horizon * d.action_dim));
  return kOk;
}

}  // namespace dpga
