// The per-tensor int8 / int16 choice of the U-Net (docs/quantization.md §1 "int8 vs int16"):
// blobs with int16 GroupNorm / Mish outputs in every combination run bit-exact on the target
// library against the host integer reference, the loader checks the records that the int16
// kernels rely on, and the quantizer's measured choice is consistent with what it reports.
#include <cstring>
#include <memory>

#include <gtest/gtest.h>

#include "dpga/dpga.h"
#include "dpga_shared/crc32.h"
#include "dpga_shared/little_endian.h"
#include "quant/int_policy.h"
#include "quant/model_blob.h"
#include "quant_fixture.h"
#include "quant/quantize.h"
#include "util/error.h"

namespace dpga::quant {
namespace {

using testing::TinyModel;

// Flags: chain i gets combination (norm, mish) = (i & 1, (i >> 1) & 1) shifted by `phase`, so
// every combination appears on block0 (FiLM consumer), block1 (add) and the final block (eps conv).
std::vector<uint8_t> pattern(const fmt::Dims& d, int phase) {
  std::vector<uint8_t> f(fmt::kMaxWideTensors, 0);
  for (int i = 0; i < fmt::unet::norm_chains(d); ++i) {
    const int c = (i + phase) & 3;
    f[2 * i] = c & 1;
    f[2 * i + 1] = (c >> 1) & 1;
  }
  return f;
}

struct Aligned {
  std::unique_ptr<uint8_t[]> raw;
  uint8_t* p;
  explicit Aligned(size_t n) : raw(new uint8_t[n + 16]()), p(raw.get() + (16 - reinterpret_cast<uintptr_t>(raw.get()) % 16) % 16) {}
};

// Runs one policy step on the target library; eps per DDIM step and actions.
struct TargetRun {
  std::vector<int16_t> eps;
  std::vector<int32_t> actions;
  Status init = kOk;
};
TargetRun run_target(const std::vector<uint8_t>& blob, const PolicySample& s, uint64_t seed) {
  TargetRun r;
  Aligned b(blob.size());
  std::memcpy(b.p, blob.data(), blob.size());
  const size_t arena = model_arena_size(b.p, blob.size());
  Aligned a(arena);
  Model m;
  r.init = model_init(&m, b.p, blob.size(), a.p, arena);
  if (r.init != kOk) return r;
  Policy pol;
  std::vector<uint8_t> tbuf(policy_tracker_buffer_size(&m));
  EXPECT_EQ(policy_init(&pol, &m, tbuf.data(), tbuf.size()), kOk);
  EXPECT_EQ(policy_reset(&pol, nullptr, 0), kOk);
  const fmt::Dims& d = m.dims;
  r.eps.resize(static_cast<size_t>(d.ddim_steps) * d.action_horizon * d.action_dim);
  r.actions.resize(static_cast<size_t>(d.action_horizon) * d.action_dim);
  const std::vector<int32_t> state = state_to_q16(s.state);
  for (int o = 0; o < d.obs_horizon; ++o) {
    const uint8_t* rgb[1] = {s.frames[o].data()};
    PolicyInput in{rgb, state.data() + static_cast<size_t>(o) * d.state_dim, seed};
    PolicyOutput out{};
    out.actions = r.actions.data();
    out.eps_trace = r.eps.data();
    EXPECT_EQ(o + 1 < d.obs_horizon ? policy_observe(&pol, in, &out) : policy_step(&pol, in, &out), kOk);
  }
  return r;
}

struct Reference {
  std::vector<int16_t> eps;
  std::vector<int32_t> actions;
};
Reference run_reference(const QuantizedModel& m, const PolicySample& s, uint64_t seed) {
  IntPolicy p(m);
  p.reset({});
  const fmt::Dims& d = m.dims;
  const std::vector<int32_t> state = state_to_q16(s.state);
  IntStepTrace t;
  for (int o = 0; o < d.obs_horizon; ++o) {
    const std::vector<const uint8_t*> rgb = {s.frames[o].data()};
    const int32_t* st = state.data() + static_cast<size_t>(o) * d.state_dim;
    t = o + 1 < d.obs_horizon ? p.observe(rgb, st) : p.step(rgb, st, seed);
  }
  Reference r;
  for (const auto& e : t.sample.eps) r.eps.insert(r.eps.end(), e.begin(), e.end());
  r.actions = t.sample.actions_q16;
  return r;
}

TEST(Wide, EveryCombinationIsBitExactOnTheTarget) {
  TinyModel t;
  const fmt::Dims d = dims_of(t.cfg, policy::Variant::kDefault);
  const std::vector<PolicySample> calib = synthetic_samples(d, 3, 11);
  for (int phase = 0; phase < 4; ++phase) {
    WideOptions w;
    w.fixed = pattern(d, phase);
    const QuantizedModel m = quantize_model(t.net, t.sn, t.an, calib, "ring", 100.0, w);
    for (int i = 0; i < fmt::kMaxWideTensors; ++i) ASSERT_EQ(m.dims.unet_wide[i], w.fixed[i]);
    const std::vector<uint8_t> blob = serialize_blob(m);
    const QuantizedModel back = parse_blob(blob.data(), blob.size());
    for (int i = 0; i < fmt::kMaxWideTensors; ++i) ASSERT_EQ(back.dims.unet_wide[i], w.fixed[i]);
    for (int si = 0; si < 2; ++si) {
      const TargetRun tr = run_target(blob, calib[si], 40 + si);
      ASSERT_EQ(tr.init, kOk) << "phase " << phase;
      const Reference rr = run_reference(back, calib[si], 40 + si);
      EXPECT_EQ(tr.eps, rr.eps) << "phase " << phase << " sample " << si;
      EXPECT_EQ(tr.actions, rr.actions) << "phase " << phase << " sample " << si;
    }
  }
}

// int16 tensors change the result (the flags reach the arithmetic) and stay close to the float
// model: the integer-vs-float RMS with every tensor int16 is no worse than with none (tiny random
// model; the bound is loose but catches an int16 path that decodes the wrong scale).
TEST(Wide, AllInt16IsCloseToTheFloatModel) {
  TinyModel t;
  const fmt::Dims d = dims_of(t.cfg, policy::Variant::kDefault);
  const std::vector<PolicySample> calib = synthetic_samples(d, 6, 1), held = synthetic_samples(d, 4, 2);
  WideOptions all;
  all.fixed.assign(fmt::kMaxWideTensors, 0);
  for (int i = 0; i < 2 * fmt::unet::norm_chains(d); ++i) all.fixed[i] = 1;
  const QuantizedModel m8 = quantize_model(t.net, t.sn, t.an, calib, "ring");
  const QuantizedModel m16 = quantize_model(t.net, t.sn, t.an, calib, "ring", 100.0, all);
  const QuantReport r8 = compare_float_int(t.net, t.sn, t.an, m8, held, 5);
  const QuantReport r16 = compare_float_int(t.net, t.sn, t.an, m16, held, 5);
  std::printf("tiny random model, action RMS: all int8 %.5f, all int16 %.5f\n", r8.action_rms, r16.action_rms);
  EXPECT_NE(r8.action_rms, r16.action_rms);
  EXPECT_LT(r16.action_rms, r8.action_rms * 1.05);
}

TEST(Wide, MeasuredChoiceMatchesItsReport) {
  TinyModel t;
  const fmt::Dims d = dims_of(t.cfg, policy::Variant::kDefault);
  const std::vector<PolicySample> calib = synthetic_samples(d, 4, 1);
  WideOptions w;
  w.select_samples = 3;
  w.max_tensors = 3;
  WideReport rep;
  const QuantizedModel m = quantize_model(t.net, t.sn, t.an, calib, "ring", 100.0, w, &rep);
  ASSERT_EQ(rep.samples, 3);
  ASSERT_EQ(static_cast<int>(rep.candidates.size()), 2 * fmt::unet::norm_chains(d));
  int chosen = 0;
  for (const WideCandidate& c : rep.candidates) {
    EXPECT_EQ(m.dims.unet_wide[c.tensor], c.chosen ? 1 : 0) << c.name;
    EXPECT_GT(c.elements, 0);
    if (c.chosen) {
      ++chosen;
      EXPECT_LT(c.rms_alone, rep.rms_int8) << c.name;  // only tensors that help alone are tried
    }
  }
  EXPECT_LE(chosen, 3);
  EXPECT_LE(rep.rms_chosen, rep.rms_int8);
  if (chosen > 0) EXPECT_LT(rep.rms_chosen, rep.rms_int8);
}

// The loader refuses int16 records the int16 kernels cannot honour: a non-zero FiLM h zero point
// before an int16 Mish output, an int16 norm output with a zero point, and flags beyond the
// model's tensors.
TEST(Wide, LoaderChecksTheInt16Records) {
  TinyModel t;
  const fmt::Dims d = dims_of(t.cfg, policy::Variant::kDefault);
  const std::vector<PolicySample> calib = synthetic_samples(d, 2, 1);
  WideOptions w;
  w.fixed = pattern(d, 3);  // chain 0: norm and mish int16
  const QuantizedModel m = quantize_model(t.net, t.sn, t.an, calib, "ring", 100.0, w);
  ASSERT_EQ(run_target(serialize_blob(m), calib[0], 1).init, kOk);
  auto init_of = [&](QuantizedModel q) { return run_target(serialize_blob(q), calib[0], 1).init; };
  QuantizedModel bad = m;
  bad.at(fmt::section_id(fmt::kUnet, fmt::unet::res_base(0) + fmt::unet::kFilm, fmt::kParams))[0] = 1;
  EXPECT_EQ(init_of(bad), kErrBlobMalformed);
  bad = m;
  bad.at(fmt::section_id(fmt::kUnet, fmt::unet::res_base(0) + fmt::unet::kB0Norm, fmt::kParams))[3] = 1;
  EXPECT_EQ(init_of(bad), kErrBlobMalformed);
  bad = m;
  bad.dims.unet_wide[2 * fmt::unet::norm_chains(d)] = 1;  // one past the last tensor
  EXPECT_THROW(serialize_blob(bad), Error);                // the writer refuses it too
}

// The int16 U-Net (Dims::unet_s16, docs/quantization.md §1 "int16 U-Net"): bit-exact on the
// target library against the host reference, and closer to the float model than the int8 U-Net.
TEST(UnetS16, BitExactOnTheTargetAndCloserToTheFloatModel) {
  TinyModel t;
  const fmt::Dims d = dims_of(t.cfg, policy::Variant::kDefault);
  const std::vector<PolicySample> calib = synthetic_samples(d, 6, 1), held = synthetic_samples(d, 4, 2);
  WideOptions w;
  w.unet_s16 = true;
  const QuantizedModel m16 = quantize_model(t.net, t.sn, t.an, calib, "ring", 100.0, w);
  ASSERT_EQ(m16.dims.unet_s16, 1);
  const std::vector<uint8_t> blob = serialize_blob(m16);
  EXPECT_EQ(le::read_u32(blob.data() + fmt::off::kVersion), 4u);
  const QuantizedModel back = parse_blob(blob.data(), blob.size());
  ASSERT_EQ(back.dims.unet_s16, 1);
  EXPECT_GT(fmt::arena_bytes(back.dims), fmt::arena_bytes(d));  // int16 skips and work buffers
  for (int si = 0; si < 3; ++si) {
    const TargetRun tr = run_target(blob, calib[si], 70 + si);
    ASSERT_EQ(tr.init, kOk);
    const Reference rr = run_reference(back, calib[si], 70 + si);
    EXPECT_EQ(tr.eps, rr.eps) << "sample " << si;
    EXPECT_EQ(tr.actions, rr.actions) << "sample " << si;
  }
  const QuantizedModel m8 = quantize_model(t.net, t.sn, t.an, calib, "ring");
  const QuantReport r8 = compare_float_int(t.net, t.sn, t.an, m8, held, 5);
  const QuantReport r16 = compare_float_int(t.net, t.sn, t.an, m16, held, 5);
  std::printf("tiny random model, action RMS: int8 U-Net %.5f, int16 U-Net %.5f; eps step 0 %.5f / %.5f\n",
              r8.action_rms, r16.action_rms, r8.eps_rms_first, r16.eps_rms_first);
  EXPECT_LT(r16.action_rms, r8.action_rms);
  EXPECT_LT(r16.eps_rms_first, r8.eps_rms_first);
}

// The loader refuses int16-U-Net records its kernels cannot honour (they ignore zero points),
// a version-3 blob that claims an int16 U-Net, and per-tensor flags next to it.
TEST(UnetS16, LoaderChecksTheRecords) {
  TinyModel t;
  const fmt::Dims d = dims_of(t.cfg, policy::Variant::kDefault);
  const std::vector<PolicySample> calib = synthetic_samples(d, 2, 1);
  WideOptions w;
  w.unet_s16 = true;
  const QuantizedModel m = quantize_model(t.net, t.sn, t.an, calib, "ring", 100.0, w);
  ASSERT_EQ(run_target(serialize_blob(m), calib[0], 1).init, kOk);
  auto init_of = [&](QuantizedModel q) { return run_target(serialize_blob(q), calib[0], 1).init; };
  const uint32_t b1 = fmt::unet::res_base(1);
  for (uint32_t layer : {b1 + fmt::unet::kB0Conv, b1 + fmt::unet::kFilm, b1 + fmt::unet::kResAdd,
                         fmt::unet::tail_base(d) + fmt::unet::kConcat}) {
    QuantizedModel bad = m;
    bad.at(fmt::section_id(fmt::kUnet, layer, fmt::kParams))[0] = 3;  // a zero point
    EXPECT_EQ(init_of(bad), kErrBlobMalformed) << section_name(fmt::section_id(fmt::kUnet, layer, 0));
  }
  QuantizedModel bad = m;
  bad.dims.unet_wide[0] = 1;
  EXPECT_THROW(serialize_blob(bad), Error);
  std::vector<uint8_t> v3 = serialize_blob(m);
  le::write_u32(v3.data() + fmt::off::kVersion, 3);
  le::write_u32(v3.data() + fmt::off::kCrc, crc32(v3.data() + fmt::kCrcStart, v3.size() - fmt::kCrcStart));
  Aligned b(v3.size());
  std::memcpy(b.p, v3.data(), v3.size());
  Aligned a(model_arena_size(b.p, v3.size()));
  Model model;
  EXPECT_EQ(model_init(&model, b.p, v3.size(), a.p, model_arena_size(b.p, v3.size())), kErrBlobMalformed);
}

}  // namespace
}  // namespace dpga::quant
