// The dp family (dp, mop-box, mop-point; format version 3): the float graph of GlobalEnc against
// DpNet, quantization quality, the target's markers against host/policy/markers.cpp, and the
// target library against the host integer reference bit for bit (golden episodes replayed through
// the public API in-process, x86-64; the cross builds replay tests/golden/tiny_*.golden).
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "dpga/dpga.h"
#include "dpga_shared/crc32.h"
#include "dpga_shared/little_endian.h"
#include "nn/rng.h"
#include "policy/markers.h"
#include "quant/golden.h"
#include "quant/int_reference.h"
#include "quant/model_blob.h"
#include "quant/quantize.h"
#include "quant_fixture.h"

namespace dpga::quant {
namespace {

using testing::TinyDpModel;

void perturb_batchnorm(policy::PolicyNet<float>& net) {
  nn::Rng rng(3, 1);
  for (auto& p : net.params().items())
    if (p.name.find("running_var") != std::string::npos)
      for (float& v : p.p->value.data) v = 0.5f + rng.uniform_f();
    else if (p.name.find("running_mean") != std::string::npos || p.name.find("bn") != std::string::npos)
      for (float& v : p.p->value.data) v += 0.2f * (rng.uniform_f() - 0.5f);
}

TEST(DpFormat, FloatGraphMatchesDpNetIncludingFoldedBatchNorm) {
  TinyDpModel t;
  perturb_batchnorm(t.net);
  FloatGraph g(t.net, t.sn, t.an);
  const fmt::Dims& d = g.dims();
  const auto samples = synthetic_samples(d, 1, 5);
  const int H = d.image_height, W = d.image_width;
  std::vector<float> chw(static_cast<size_t>(3) * H * W);
  policy::image_to_network(samples[0].frames[0].data(), H, W, chw.data());
  policy::FrameEncoding want;
  t.net.encode_frame(chw.data(), want);
  const FloatGraph::Encoding got = g.encode(samples[0].frames[0].data());
  ASSERT_EQ(got.features[0].size(), want.features.size());
  for (size_t i = 0; i < want.features.size(); ++i) EXPECT_NEAR(got.features[0][i], want.features[i], 2e-4) << i;
  EXPECT_TRUE(got.keypoints[0].empty());
  std::vector<policy::FrameEncoding> fr(d.obs_horizon, want);
  std::vector<float> state_norm(d.obs_horizon * d.state_dim), cond(t.net.cond_dim());
  for (int i = 0; i < d.obs_horizon * d.state_dim; ++i) state_norm[i] = t.sn.normalize(i % d.state_dim, samples[0].state[i]);
  t.net.condition(fr.data(), state_norm.data(), nullptr, cond.data());
  ASSERT_EQ(static_cast<int>(cond.size()), d.cond_dim());
  std::vector<FloatGraph::Encoding> fe(d.obs_horizon, got);
  const std::vector<float> mg = g.mish_cond(fe.data(), samples[0].state.data(), nullptr);
  std::vector<float> x(d.action_horizon * d.action_dim);
  for (size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.7 * i);
  for (int k : {0, d.ddim_steps - 1}) {
    std::vector<float> eps_want(x.size());
    t.net.predict_eps(x.data(), d.ddim_timesteps[k], cond.data(), eps_want.data());
    const std::vector<float> eps_got = g.unet(x, k, mg);
    for (size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(eps_got[i], eps_want[i], 2e-4) << k << " " << i;
  }
}

struct QuantizedDp {
  TinyDpModel t;
  std::vector<PolicySample> calib;
  QuantizedModel m;
  explicit QuantizedDp(policy::Variant v) : t(v) {
    const fmt::Dims d = dims_of(t.cfg, v);
    calib = synthetic_samples(d, 6, 11);
    m = quantize_model(t.net, t.sn, t.an, calib, "ring");
  }
};

TEST(DpFormat, IntegerReferenceIsCloseToTheFloatModel) {
  QuantizedDp q(policy::Variant::kDp);
  const auto held = synthetic_samples(q.m.dims, 4, 99);
  const QuantReport r = compare_float_int(q.t.net, q.t.sn, q.t.an, q.m, held, 5);
  std::printf("tiny random dp: actions RMS %.4f (max %.4f), eps RMS %.4f\n", r.action_rms, r.action_max, r.eps_rms_first);
  EXPECT_LT(r.eps_rms_first, 0.15);
  EXPECT_LT(r.action_rms, 0.15);
  // The global features are not degenerate.
  const IntReference ref(q.m);
  const FrameTrace f = ref.encode_frame(q.calib[0].frames[0].data());
  int distinct = 0;
  for (int8_t v : f.cameras[0].features) distinct += v != f.cameras[0].features[0];
  EXPECT_GT(distinct, 4);
  for (int16_t p : f.cameras[0].spatial_probs) EXPECT_GE(p, 0);
}

TEST(DpFormat, BlobRoundTripAndVersionRules) {
  QuantizedDp q(policy::Variant::kMopPoint);
  const std::vector<uint8_t> b = serialize_blob(q.m);
  EXPECT_EQ(le::read_u32(b.data() + fmt::off::kVersion), fmt::kVersion);
  const QuantizedModel back = parse_blob(b.data(), b.size());
  EXPECT_EQ(back.dims.variant, fmt::kVariantMopPoint);
  EXPECT_EQ(back.dims.spatial_keypoints, 32);
  EXPECT_EQ(serialize_blob(back), b);
  // The same blob claiming an older or a newer version is refused as such.
  auto with_version = [&](uint32_t v) {
    std::vector<uint8_t> c = b;
    le::write_u32(c.data() + fmt::off::kVersion, v);
    le::write_u32(c.data() + fmt::off::kCrc, crc32(c.data() + fmt::kCrcStart, c.size() - fmt::kCrcStart));
    return c;
  };
  for (uint32_t v : {fmt::kMinVersion - 1, fmt::kVersion + 1}) {
    const std::vector<uint8_t> c = with_version(v);
    try {
      parse_blob(c.data(), c.size());
      ADD_FAILURE() << "version " << v << " accepted";
    } catch (const BlobError& e) {
      EXPECT_EQ(e.kind(), BlobErrorKind::kBadVersion);
    }
    // The target loader agrees.
    std::vector<uint8_t> blob(c.size() + 16), arena(fmt::arena_bytes(q.m.dims) + 16);
    uint8_t* bp = blob.data() + (16 - reinterpret_cast<uintptr_t>(blob.data()) % 16) % 16;
    uint8_t* ap = arena.data() + (16 - reinterpret_cast<uintptr_t>(arena.data()) % 16) % 16;
    std::memcpy(bp, c.data(), c.size());
    Model model;
    EXPECT_EQ(model_init(&model, bp, c.size(), ap, fmt::arena_bytes(q.m.dims)), kErrBlobBadVersion);
  }
}

TEST(DpFormat, TargetMarkersArePixelForPixelTheHostMarkers) {
  for (int W : {1, 20, 21, 63, 64, 128, 320, 1024})
    for (int H : {48}) {
      const policy::MarkerStyle hs = policy::default_marker_style(W);
      const MarkerStyle ts = marker_default_style(W);
      EXPECT_EQ(ts.box_half, hs.box_half) << W;
      EXPECT_EQ(ts.thickness, hs.thickness) << W;
      EXPECT_EQ(ts.dot_radius, hs.dot_radius) << W;
      (void)H;
    }
  nn::Rng rng(17, 3);
  int differing = 0, painted = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int W = trial % 2 ? 128 : 64, H = trial % 2 ? 96 : 48, K = 1 + trial % 4;
    const bool box = trial % 3 == 0;
    policy::MarkerStyle hs = policy::default_marker_style(W);
    if (trial % 5 == 0) hs.box_half = 1 + trial % 9, hs.thickness = 1 + trial % 3, hs.dot_radius = 1 + trial % 7;
    const MarkerStyle ts{hs.box_half, hs.thickness, hs.dot_radius};
    std::vector<uint8_t> base(static_cast<size_t>(W) * H * 3);
    for (auto& v : base) v = static_cast<uint8_t>(rng.next_u64());
    std::vector<TrackPoint> px(K);
    std::vector<double> pd(2 * K);
    std::vector<uint8_t> valid(K);
    std::vector<int32_t> on(K);
    for (int k = 0; k < K; ++k) {
      // Anywhere from well outside to well inside, with half-pixel ties and exact radii hit often.
      const double span = trial % 7 == 0 ? 0.5 : 1.0 / 65536.0;
      px[k].x = static_cast<int32_t>(std::floor(((rng.uniform() * 1.4 - 0.2) * W) / span) * span * 65536.0);
      px[k].y = static_cast<int32_t>(std::floor(((rng.uniform() * 1.4 - 0.2) * H) / span) * span * 65536.0);
      pd[2 * k] = px[k].x / 65536.0;
      pd[2 * k + 1] = px[k].y / 65536.0;
      valid[k] = on[k] = rng.uniform() < 0.8;
    }
    std::vector<uint8_t> host = base, target = base;
    policy::draw_markers_hwc(host.data(), W, H, pd.data(), valid.data(), K,
                             box ? policy::MarkerKind::kBox : policy::MarkerKind::kPoint, hs);
    ASSERT_EQ(draw_markers_u8(target.data(), W, H, px.data(), on.data(), K, box ? kMarkerBox : kMarkerPoint, ts), kOk);
    differing += host != target;
    painted += host != base;
  }
  EXPECT_EQ(differing, 0);
  EXPECT_GT(painted, 200);  // the comparison is not vacuous
}

// Replays golden episodes (the host integer reference of the control loop) through the target's
// public API and counts differing outputs.
int replay_mismatches(const QuantizedModel& m, const std::vector<uint8_t>& bytes, const GoldenSet& g, int* steps) {
  const fmt::Dims& d = m.dims;
  std::vector<uint8_t> blob(bytes.size() + 16), arena(fmt::arena_bytes(d) + 16 + 64, 0xA5);
  uint8_t* bp = blob.data() + (16 - reinterpret_cast<uintptr_t>(blob.data()) % 16) % 16;
  uint8_t* ap = arena.data() + (16 - reinterpret_cast<uintptr_t>(arena.data()) % 16) % 16;
  std::memcpy(bp, bytes.data(), bytes.size());
  Model model;
  EXPECT_EQ(model_init(&model, bp, bytes.size(), ap, fmt::arena_bytes(d)), kOk);
  std::vector<uint8_t> trk(policy_tracker_buffer_size(&model));
  Policy pol;
  EXPECT_EQ(policy_init(&pol, &model, trk.data(), trk.size()), kOk);
  const GoldenInputs in = golden_inputs(g);
  const int CK = d.cameras * d.keypoints, TaDa = d.action_horizon * d.action_dim;
  const size_t image_bytes = static_cast<size_t>(d.image_width) * d.image_height * 3;
  int bad = 0;
  *steps = 0;
  auto cmp = [&](const std::string& name, const auto* got, size_t n) {
    const auto it = g.find(name);
    if (it == g.end() || it->second.values.size() != n) return void(++bad);
    for (size_t i = 0; i < n; ++i)
      if (static_cast<int64_t>(got[i]) != it->second.values[i]) return void(++bad);
  };
  for (size_t e = 0; e < in.episodes.size(); ++e) {
    const GoldenEpisode& ep = in.episodes[e];
    std::vector<dpga::KeypointOverride> ov;
    for (size_t i = 0; i + 3 < ep.clicks.size(); i += 4) ov.push_back({ep.clicks[i], ep.clicks[i + 1], {ep.clicks[i + 2], ep.clicks[i + 3]}});
    TrackLossRule rule = policy_default_track_loss_rule();
    if (!ep.track_loss_rule.empty()) rule = {ep.track_loss_rule[0], ep.track_loss_rule[1], ep.track_loss_rule[2]};
    EXPECT_EQ(policy_set_track_loss_rule(&pol, rule), kOk);
    EXPECT_EQ(policy_reset(&pol, ov.data(), static_cast<int32_t>(ov.size())), kOk);
    for (size_t j = 0; j < ep.calls.size(); ++j) {
      const GoldenFrame& fr = in.frames.at(ep.frame_ids[j]);
      std::vector<const uint8_t*> rgb;
      for (int c = 0; c < d.cameras; ++c) rgb.push_back(fr.rgb.data() + c * image_bytes);
      std::vector<int32_t> actions(TaDa), kp(2 * CK), feat_dummy;
      std::vector<int8_t> features(static_cast<size_t>(CK) * d.d_model);
      std::vector<int16_t> sample(TaDa), eps(static_cast<size_t>(d.ddim_steps) * TaDa);
      std::vector<TrackPoint> tracked(CK);
      std::vector<uint8_t> status(CK);
      PolicyInput pin{rgb.data(), ep.state_q16.data() + j * d.state_dim, static_cast<uint64_t>(ep.seeds[j])};
      PolicyOutput out{};
      out.actions = actions.data();
      out.sample = sample.data();
      out.features = features.data();
      out.tracked_px = tracked.data();
      out.track_status = status.data();
      out.eps_trace = eps.data();
      const uint8_t call = ep.calls[j];
      const Status s = call == kCallTrack     ? policy_track(&pol, rgb.data(), tracked.data(), status.data())
                       : call == kCallObserve ? policy_observe(&pol, pin, &out)
                                              : policy_step(&pol, pin, &out);
      EXPECT_EQ(s, kOk);
      char q[32];
      std::snprintf(q, sizeof q, "ep%zu/c%02zu/", e, j);
      std::vector<int32_t> px(2 * CK);
      for (int i = 0; i < CK; ++i) px[2 * i] = tracked[i].x, px[2 * i + 1] = tracked[i].y;
      cmp(std::string(q) + "tracked_px_q16", px.data(), px.size());
      cmp(std::string(q) + "track_status", status.data(), status.size());
      if (call == kCallTrack) continue;
      cmp(std::string(q) + "features", features.data(), static_cast<size_t>(d.cameras) * d.cond_vectors() * d.d_model);
      if (call != kCallStep) continue;
      ++*steps;
      for (int k = 0; k < d.ddim_steps; ++k) cmp(std::string(q) + "eps" + std::to_string(k), eps.data() + k * TaDa, TaDa);
      cmp(std::string(q) + "actions_q16", actions.data(), actions.size());
    }
  }
  for (size_t i = fmt::arena_bytes(d); i < fmt::arena_bytes(d) + 64; ++i) EXPECT_EQ(ap[i], 0xA5) << "guard byte " << i;
  return bad;
}

class DpFamilyBitExact : public ::testing::TestWithParam<policy::Variant> {};

TEST_P(DpFamilyBitExact, TargetEqualsTheIntegerReference) {
  QuantizedDp q(GetParam());
  const std::vector<uint8_t> bytes = serialize_blob(q.m);
  const fmt::Dims& d = q.m.dims;
  // Without markers the mop variants would not exercise their drawing: the plan clicks 8 of 9 episodes.
  const GoldenInputs in = plan_golden_episodes(d, synthetic_golden_frames(d, 14, 4), 2026);
  const GoldenSet g = make_golden(q.m, bytes, in);
  int steps = 0;
  EXPECT_EQ(replay_mismatches(q.m, bytes, g, &steps), 0);
  EXPECT_EQ(steps, 27);
  // The markers change what the mop encoder sees: a clicked episode differs from a plain replay.
  if (fmt::draws_markers(d.variant)) {
    const IntReference ref(q.m);
    std::vector<uint8_t> plain = in.frames[1].rgb, marked = plain;
    const double p[2] = {d.image_width / 2.0, d.image_height / 2.0};
    policy::draw_markers_hwc(marked.data(), d.image_width, d.image_height, p, nullptr, 1,
                             d.variant == fmt::kVariantMopBox ? policy::MarkerKind::kBox : policy::MarkerKind::kPoint,
                             policy::default_marker_style(d.image_width));
    EXPECT_NE(ref.encode_frame(plain.data()).cameras[0].spatial_probs,
              ref.encode_frame(marked.data()).cameras[0].spatial_probs);
  }
}

INSTANTIATE_TEST_SUITE_P(Variants, DpFamilyBitExact,
                         ::testing::Values(policy::Variant::kDp, policy::Variant::kMopBox, policy::Variant::kMopPoint),
                         [](const auto& i) {
                           std::string n = policy::variant_name(i.param);
                           for (char& c : n) c = c == '-' ? '_' : c;
                           return n;
                         });

TEST(DpFormat, DpTakesNoPromptsMopDoes) {
  for (policy::Variant v : {policy::Variant::kDp, policy::Variant::kMopPoint}) {
    QuantizedDp q(v);
    const std::vector<uint8_t> bytes = serialize_blob(q.m);
    std::vector<uint8_t> blob(bytes.size() + 16), arena(fmt::arena_bytes(q.m.dims) + 16);
    uint8_t* bp = blob.data() + (16 - reinterpret_cast<uintptr_t>(blob.data()) % 16) % 16;
    uint8_t* ap = arena.data() + (16 - reinterpret_cast<uintptr_t>(arena.data()) % 16) % 16;
    std::memcpy(bp, bytes.data(), bytes.size());
    Model model;
    ASSERT_EQ(model_init(&model, bp, bytes.size(), ap, fmt::arena_bytes(q.m.dims)), kOk);
    std::vector<uint8_t> trk(policy_tracker_buffer_size(&model));
    Policy pol;
    ASSERT_EQ(policy_init(&pol, &model, trk.data(), trk.size()), kOk);
    const dpga::KeypointOverride click{0, 0, {10 << 16, 10 << 16}};
    EXPECT_EQ(policy_reset(&pol, &click, 1), v == policy::Variant::kDp ? kErrInvalidArgument : kOk);
  }
}

}  // namespace
}  // namespace dpga::quant
