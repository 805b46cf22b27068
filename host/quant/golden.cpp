#include "quant/golden.h"

#include <cstdio>
#include <fstream>
#include <iterator>

#include "dpga_shared/crc32.h"
#include "dpga_shared/little_endian.h"
#include "nn/rng.h"
#include "quant/int_policy.h"
#include "quant/int_reference.h"
#include "quant/quantize.h"
#include "util/error.h"

namespace dpga::quant {

namespace {
constexpr char kGoldenMagic[8] = {'D', 'G', 'O', 'L', 'D', 'E', 'N', '1'};

template <typename T>
GoldenArray arr(uint32_t dtype, const std::vector<T>& v) {
  return GoldenArray{dtype, std::vector<int64_t>(v.begin(), v.end())};
}
}  // namespace

std::vector<uint8_t> serialize_golden(const GoldenSet& g) {
  std::vector<uint8_t> b(kGoldenMagic, kGoldenMagic + 8);
  auto u32 = [&](uint32_t v) {
    uint8_t t[4];
    le::write_u32(t, v);
    b.insert(b.end(), t, t + 4);
  };
  u32(static_cast<uint32_t>(g.size()));
  for (const auto& [name, a] : g) {
    require(name.size() < 65536, "golden: name too long");
    b.push_back(static_cast<uint8_t>(name.size()));
    b.push_back(static_cast<uint8_t>(name.size() >> 8));
    b.insert(b.end(), name.begin(), name.end());
    u32(a.dtype);
    u32(static_cast<uint32_t>(a.values.size()));
    const uint32_t w = fmt::dtype_bytes(a.dtype);
    require(w != 0, "golden: bad dtype for " + name);
    for (int64_t v : a.values) {
      uint8_t t[8];
      le::write_u64(t, static_cast<uint64_t>(v));
      b.insert(b.end(), t, t + w);
    }
  }
  u32(crc32(b.data(), b.size()));
  return b;
}

GoldenSet parse_golden(const std::vector<uint8_t>& b) {
  require(b.size() >= 16 && std::equal(kGoldenMagic, kGoldenMagic + 8, b.begin()), "golden: not a golden-vector file");
  require(crc32(b.data(), b.size() - 4) == le::read_u32(b.data() + b.size() - 4), "golden: CRC mismatch");
  size_t p = 8;
  auto need = [&](size_t n) { require(p + n <= b.size() - 4, "golden: truncated"); };
  need(4);
  const uint32_t n = le::read_u32(b.data() + p);
  p += 4;
  GoldenSet g;
  for (uint32_t i = 0; i < n; ++i) {
    need(2);
    const size_t len = le::read_u16(b.data() + p);
    p += 2;
    need(len + 8);
    const std::string name(reinterpret_cast<const char*>(b.data() + p), len);
    p += len;
    GoldenArray a;
    a.dtype = le::read_u32(b.data() + p);
    const uint32_t count = le::read_u32(b.data() + p + 4);
    p += 8;
    const uint32_t w = fmt::dtype_bytes(a.dtype);
    require(w != 0, "golden: bad dtype");
    need(size_t(count) * w);
    a.values.resize(count);
    for (uint32_t j = 0; j < count; ++j, p += w) {
      const uint8_t* q = b.data() + p;
      switch (a.dtype) {
        case fmt::kI8: a.values[j] = static_cast<int8_t>(q[0]); break;
        case fmt::kU8: a.values[j] = q[0]; break;
        case fmt::kI16: a.values[j] = le::read_i16(q); break;
        case fmt::kU16: a.values[j] = le::read_u16(q); break;
        case fmt::kI32: a.values[j] = le::read_i32(q); break;
        default: a.values[j] = le::read_i64(q); break;
      }
    }
    g[name] = std::move(a);
  }
  return g;
}

GoldenSet read_golden_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  require(f.good(), "cannot open golden file '" + path + "'");
  return parse_golden(std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>()));
}

namespace {

std::string ep_prefix(int e) { return "ep" + std::to_string(e) + "/"; }
std::string call_prefix(int e, int j) {
  char b[32];
  std::snprintf(b, sizeof b, "ep%d/c%02d/", e, j);
  return b;
}

}  // namespace

std::vector<GoldenFrame> synthetic_golden_frames(const fmt::Dims& d, int count, uint64_t seed) {
  std::vector<GoldenFrame> out;
  nn::Rng rng(seed, 0x5f4a);
  for (const PolicySample& s : synthetic_samples(d, (count + d.obs_horizon - 1) / d.obs_horizon, seed))
    for (const auto& f : s.frames) {
      if (static_cast<int>(out.size()) >= count) break;
      GoldenFrame g;
      g.rgb = f;
      for (int i = 0; i < d.state_dim; ++i) g.state_q16.push_back(static_cast<int32_t>((rng.uniform() * 2 - 1) * 65536));
      for (int k = 0; k < d.cameras * d.keypoints; ++k) {
        g.label_px.push_back(static_cast<int32_t>(rng.uniform() * (d.image_width - 1) * 65536));
        g.label_px.push_back(static_cast<int32_t>(rng.uniform() * (d.image_height - 1) * 65536));
      }
      out.push_back(std::move(g));
    }
  return out;
}

GoldenInputs plan_golden_episodes(const fmt::Dims& d, std::vector<GoldenFrame> frames, uint64_t seed) {
  constexpr int kEpisodes = 9, kSequential = 7;  // 7, 8: frame jumps, template check
  const uint8_t pattern[] = {kCallStep, kCallTrack, kCallTrack, kCallObserve, kCallStep, kCallTrack, kCallObserve, kCallStep};
  const int N = static_cast<int>(sizeof pattern), K = d.keypoints, C = d.cameras;
  require(static_cast<int>(frames.size()) >= kSequential + N - 1,  // the jumps stay within frames 0..13
          "golden: need at least " + std::to_string(kSequential + N - 1) + " frames");
  GoldenInputs in;
  in.frames = std::move(frames);
  nn::Rng rng(seed, 0x601d);
  auto offset = [&](double r) { return static_cast<int32_t>((rng.uniform() * 2 - 1) * r * 65536); };
  for (int e = 0; e < kEpisodes; ++e) {
    GoldenEpisode ep;
    for (int j = 0; j < N; ++j) {
      const int jumps[] = {0, 1, 2, 13, 3, 12, 4, 11};
      const int f = e < kSequential ? e + j : jumps[j];
      ep.frame_ids.push_back(f);
      ep.calls.push_back(pattern[j]);
      std::vector<int32_t> st = in.frames[f].state_q16;
      if (e == 5) st[0] = INT32_MAX, st[1] = INT32_MIN, st[d.state_dim - 1] = INT32_MAX;  // saturates
      ep.state_q16.insert(ep.state_q16.end(), st.begin(), st.end());
      ep.seeds.push_back(static_cast<int64_t>(rng.next_u64()));
    }
    const std::vector<int32_t>& lab = in.frames[ep.frame_ids[0]].label_px;
    if (e >= kSequential) ep.track_loss_rule = {e == kSequential ? 1 : 0, 11, 29491};  // NCC 0.9
    for (int c = 0; c < C && d.variant != fmt::kVariantDp; ++c)  // dp takes no prompts
      for (int k = 0; k < K; ++k) {
        // Keypoint 0 of each camera is the task's dynamic one in every task (docs/sim.md).
        const bool first = k == 0,
                   pick = e == 1 || e == 5 ? first : e == 2 ? !first : e == 3 || e == 4 || e >= 6;
        if (!pick) continue;
        int32_t x = lab[2 * (c * K + k)], y = lab[2 * (c * K + k) + 1];
        if (e == 2 || e == 3 || e >= kSequential) x += offset(3), y += offset(3);  // a person's click
        if (e == 4) x = k % 2 == 0 ? -5 * 65536 : (d.image_width + 7) * 65536, y = (d.image_height + 3) * 65536;
        if (e == 6) x = static_cast<int32_t>(rng.uniform() * (d.image_width - 1) * 65536),
                    y = static_cast<int32_t>(rng.uniform() * (d.image_height - 1) * 65536);  // anywhere
        ep.clicks.insert(ep.clicks.end(), {c, k, x, y});
      }
    in.episodes.push_back(std::move(ep));
  }
  return in;
}

GoldenSet make_golden(const QuantizedModel& m, const std::vector<uint8_t>& blob, const GoldenInputs& in) {
  const fmt::Dims& d = m.dims;
  GoldenSet g;
  g["model/crc32"] = GoldenArray{fmt::kI64, {static_cast<int64_t>(crc32(blob.data(), blob.size()))}};
  g["model/bytes"] = GoldenArray{fmt::kI64, {static_cast<int64_t>(blob.size())}};
  g["meta/frames"] = GoldenArray{fmt::kI32, {static_cast<int64_t>(in.frames.size())}};
  g["meta/episodes"] = GoldenArray{fmt::kI32, {static_cast<int64_t>(in.episodes.size())}};
  const size_t image_bytes = static_cast<size_t>(d.image_width) * d.image_height * 3;
  for (size_t f = 0; f < in.frames.size(); ++f) {
    const std::string p = "frame" + std::to_string(f) + "/";
    require(in.frames[f].rgb.size() == image_bytes * d.cameras, "golden: frame " + std::to_string(f) + " has the wrong size");
    g[p + "image"] = arr(fmt::kU8, in.frames[f].rgb);
    g[p + "state_q16"] = arr(fmt::kI32, in.frames[f].state_q16);
    g[p + "label_px_q16"] = arr(fmt::kI32, in.frames[f].label_px);
  }
  IntPolicy pol(m);
  int steps = 0;
  for (size_t e = 0; e < in.episodes.size(); ++e) {
    const GoldenEpisode& ep = in.episodes[e];
    const std::string p = ep_prefix(static_cast<int>(e));
    g[p + "frame_ids"] = arr(fmt::kI32, ep.frame_ids);
    g[p + "calls"] = arr(fmt::kU8, ep.calls);
    g[p + "state_q16"] = arr(fmt::kI32, ep.state_q16);
    g[p + "seeds"] = GoldenArray{fmt::kI64, ep.seeds};
    g[p + "clicks"] = arr(fmt::kI32, ep.clicks);
    IntTrackLossRule rule;
    if (!ep.track_loss_rule.empty()) {
      require(ep.track_loss_rule.size() == 3, "golden: track_loss_rule needs 3 values");
      g[p + "track_loss_rule"] = arr(fmt::kI32, ep.track_loss_rule);
      rule = {ep.track_loss_rule[0], ep.track_loss_rule[1], ep.track_loss_rule[2]};
    }
    pol.set_track_loss_rule(rule);
    std::vector<IntClick> clicks;
    for (size_t i = 0; i + 3 < ep.clicks.size(); i += 4)
      clicks.push_back({ep.clicks[i], ep.clicks[i + 1], ep.clicks[i + 2], ep.clicks[i + 3]});
    pol.reset(clicks);
    for (size_t j = 0; j < ep.calls.size(); ++j) {
      const GoldenFrame& fr = in.frames.at(ep.frame_ids[j]);
      std::vector<const uint8_t*> rgb;
      for (int c = 0; c < d.cameras; ++c) rgb.push_back(fr.rgb.data() + c * image_bytes);
      const int32_t* state = ep.state_q16.data() + j * d.state_dim;
      const uint8_t call = ep.calls[j];
      const IntStepTrace t = call == kCallTrack     ? pol.track(rgb)
                             : call == kCallObserve ? pol.observe(rgb, state)
                                                    : pol.step(rgb, state, static_cast<uint64_t>(ep.seeds[j]));
      const std::string q = call_prefix(static_cast<int>(e), static_cast<int>(j));
      g[q + "tracked_px_q16"] = arr(fmt::kI32, t.tracked_px);
      g[q + "track_status"] = arr(fmt::kU8, t.track_status);
      g[q + "lost_count"] = arr(fmt::kI32, t.lost_count);
      if (call == kCallTrack) continue;
      if (!fmt::is_global_family(d.variant)) {  // the dp family predicts no keypoints
        g[q + "keypoints_unit_q16"] = arr(fmt::kI32, t.keypoints_unit);
        g[q + "keypoints_px_q16"] = arr(fmt::kI32, t.keypoints_px);
      }
      g[q + "features"] = arr(fmt::kI8, t.features);
      if (call != kCallStep) continue;
      ++steps;
      g[q + "mish_cond"] = arr(fmt::kI8, t.mish_cond);
      g[q + "x_init"] = arr(fmt::kI16, t.sample.x_init);
      for (int k = 0; k < d.ddim_steps; ++k) {
        g[q + "eps" + std::to_string(k)] = arr(fmt::kI16, t.sample.eps[k]);
        g[q + "x" + std::to_string(k)] = arr(fmt::kI16, t.sample.x[k]);
      }
      g[q + "actions_q16"] = arr(fmt::kI32, t.sample.actions_q16);
    }
  }
  g["meta/steps"] = GoldenArray{fmt::kI32, {steps}};
  return g;
}

GoldenInputs golden_inputs(const GoldenSet& g) {
  auto get = [&](const std::string& name) -> const std::vector<int64_t>& {
    const auto it = g.find(name);
    require(it != g.end(), "golden: record '" + name + "' missing");
    return it->second.values;
  };
  auto i32 = [&](const std::string& name) {
    const auto& v = get(name);
    return std::vector<int32_t>(v.begin(), v.end());
  };
  GoldenInputs in;
  const int F = static_cast<int>(get("meta/frames").at(0)), E = static_cast<int>(get("meta/episodes").at(0));
  for (int f = 0; f < F; ++f) {
    const std::string p = "frame" + std::to_string(f) + "/";
    GoldenFrame fr;
    const auto& img = get(p + "image");
    fr.rgb.assign(img.begin(), img.end());
    fr.state_q16 = i32(p + "state_q16");
    fr.label_px = i32(p + "label_px_q16");
    in.frames.push_back(std::move(fr));
  }
  for (int e = 0; e < E; ++e) {
    const std::string p = ep_prefix(e);
    GoldenEpisode ep;
    ep.frame_ids = i32(p + "frame_ids");
    const auto& calls = get(p + "calls");
    ep.calls.assign(calls.begin(), calls.end());
    ep.state_q16 = i32(p + "state_q16");
    ep.seeds = get(p + "seeds");
    ep.clicks = i32(p + "clicks");
    if (g.count(p + "track_loss_rule")) ep.track_loss_rule = i32(p + "track_loss_rule");
    in.episodes.push_back(std::move(ep));
  }
  return in;
}

}  // namespace dpga::quant
