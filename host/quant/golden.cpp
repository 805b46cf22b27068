#include "quant/golden.h"

#include <fstream>
#include <iterator>

#include "dpga_shared/crc32.h"
#include "dpga_shared/little_endian.h"
#include "nn/rng.h"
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

GoldenSet make_golden(const QuantizedModel& m, const std::vector<uint8_t>& blob, const GoldenOptions& opt) {
  require(opt.cases >= 1 && opt.frames >= 1, "golden: need at least one case and one frame");
  const fmt::Dims& d = m.dims;
  const IntReference ref(m);
  GoldenSet g;
  g["model/crc32"] = GoldenArray{fmt::kI64, {static_cast<int64_t>(crc32(blob.data(), blob.size()))}};
  g["model/bytes"] = GoldenArray{fmt::kI64, {static_cast<int64_t>(blob.size())}};
  g["meta/cases"] = GoldenArray{fmt::kI32, {opt.cases}};
  g["meta/frames"] = GoldenArray{fmt::kI32, {opt.frames}};
  // Frame pool: synthetic scenes (each sample's To frames flattened into the pool).
  std::vector<std::vector<uint8_t>> pool;
  for (const PolicySample& s : synthetic_samples(d, (opt.frames + d.obs_horizon - 1) / d.obs_horizon, opt.seed))
    for (const auto& f : s.frames)
      if (static_cast<int>(pool.size()) < opt.frames) pool.push_back(f);
  std::vector<FrameTrace> traces;
  for (int f = 0; f < opt.frames; ++f) {
    const std::string p = "frame" + std::to_string(f) + "/";
    g[p + "image"] = arr(fmt::kU8, pool[f]);
    traces.push_back(ref.encode_frame(pool[f].data()));
    for (int c = 0; c < d.cameras; ++c) {
      const CameraTrace& t = traces.back().cameras[c];
      const std::string q = p + "cam" + std::to_string(c) + "/";
      g[q + "stem"] = arr(fmt::kI8, t.stem);
      g[q + "backbone"] = arr(fmt::kI8, t.backbone);
      g[q + "tokens"] = arr(fmt::kI8, t.tokens);
      for (size_t l = 0; l < t.encoder_layers.size(); ++l) g[q + "encoder" + std::to_string(l)] = arr(fmt::kI8, t.encoder_layers[l]);
      g[q + "memory_pos"] = arr(fmt::kI8, t.memory_pos);
      for (size_t l = 0; l < t.decoder_layers.size(); ++l) g[q + "decoder" + std::to_string(l)] = arr(fmt::kI8, t.decoder_layers[l]);
      g[q + "features"] = arr(fmt::kI8, t.features);
      g[q + "keypoints_unit_q16"] = arr(fmt::kI32, t.keypoints_q16);
      std::vector<int32_t> px(t.keypoints_q16.size());
      for (size_t i = 0; i < px.size(); ++i)
        px[i] = unit_to_pixel_q16(t.keypoints_q16[i], i % 2 == 0 ? d.image_width : d.image_height);
      g[q + "keypoints_px_q16"] = arr(fmt::kI32, px);
    }
  }
  nn::Rng rng(opt.seed, 0x601d);
  const int CK = d.cameras * d.keypoints;
  for (int ci = 0; ci < opt.cases; ++ci) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "case%02d/", ci);
    const std::string p = buf;
    std::vector<int32_t> ids(d.obs_horizon);
    for (int o = 0; o < d.obs_horizon; ++o) ids[o] = static_cast<int32_t>((ci + o) % opt.frames);
    std::vector<FrameTrace> fr;
    for (int id : ids) fr.push_back(traces[id]);
    // Raw state in Q16: within the limits mostly, extreme (saturating) on case 3.
    std::vector<int32_t> state(static_cast<size_t>(d.obs_horizon) * d.state_dim);
    for (int32_t& s : state) s = static_cast<int32_t>((rng.uniform() * 6 - 3) * 65536);
    if (ci == 3) state[0] = INT32_MAX, state[1] = INT32_MIN;
    const uint64_t seed = rng.next_u64();
    std::vector<KeypointOverride> ov;
    std::vector<int32_t> mask_all, unit_all;
    if (ci % 2 == 1) {
      ov.resize(d.obs_horizon);
      for (int o = 0; o < d.obs_horizon; ++o) {
        ov[o].mask.assign(CK, 0);
        ov[o].unit_q16.assign(2 * CK, 0);
        for (int k = 0; k < CK; ++k) {
          ov[o].mask[k] = (k + ci / 2) % 2 == 0 ? 1 : 0;  // a subset of the keypoints
          // A click in pixels (sometimes outside the image: clamped), converted to unit Q16.
          const double px = rng.uniform() * 1.2 * d.image_width - 0.1 * d.image_width;
          const double py = rng.uniform() * 1.2 * d.image_height - 0.1 * d.image_height;
          ov[o].unit_q16[2 * k] = pixel_to_unit_q16(static_cast<int32_t>(px * 65536), d.image_width);
          ov[o].unit_q16[2 * k + 1] = pixel_to_unit_q16(static_cast<int32_t>(py * 65536), d.image_height);
        }
        mask_all.insert(mask_all.end(), ov[o].mask.begin(), ov[o].mask.end());
        unit_all.insert(unit_all.end(), ov[o].unit_q16.begin(), ov[o].unit_q16.end());
      }
    }
    std::vector<int8_t> merged;
    const std::vector<int8_t> mg = ref.condition(fr.data(), state.data(), ov.empty() ? nullptr : ov.data(), &merged);
    const SampleTrace st = ref.sample(mg, seed);
    g[p + "frame_ids"] = arr(fmt::kI32, ids);
    g[p + "state_q16"] = arr(fmt::kI32, state);
    g[p + "seed"] = GoldenArray{fmt::kI64, {static_cast<int64_t>(seed)}};
    g[p + "override_mask"] = arr(fmt::kU8, mask_all);
    g[p + "override_unit_q16"] = arr(fmt::kI32, unit_all);
    g[p + "merged_z"] = arr(fmt::kI8, merged);
    g[p + "mish_cond"] = arr(fmt::kI8, mg);
    g[p + "x_init"] = arr(fmt::kI16, st.x_init);
    for (int k = 0; k < d.ddim_steps; ++k) {
      g[p + "eps" + std::to_string(k)] = arr(fmt::kI16, st.eps[k]);
      g[p + "x" + std::to_string(k)] = arr(fmt::kI16, st.x[k]);
    }
    g[p + "actions_q16"] = arr(fmt::kI32, st.actions_q16);
  }
  return g;
}

}  // namespace dpga::quant
