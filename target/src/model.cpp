// Model loader: every check of docs/model-format.md section 1 in the specified order, the
// parameter ranges of section 5, and the arena plan (checked once so the stages never fail).
#include <string.h>

#include "dpga/dpga.h"
#include "dpga_shared/crc32.h"
#include "dpga_shared/little_endian.h"
#include "kernels/wide.h"  // group_norm_s16
#include "model_internal.h"

namespace dpga {
namespace detail {

namespace {
// The table entry of section `id` (binary search: ids are strictly ascending), or null.
const uint8_t* entry(const Model& m, uint32_t id) {
  const uint8_t* table = m.blob + fmt::kHeaderBytes;
  uint32_t lo = 0, hi = m.section_count;
  while (lo < hi) {
    const uint32_t mid = lo + (hi - lo) / 2;
    const uint8_t* e = table + fmt::kSectionEntryBytes * mid;
    const uint32_t got = le::read_u32(e);
    if (got == id) return e;
    if (got < id) lo = mid + 1; else hi = mid;
  }
  return nullptr;
}
}  // namespace

const uint8_t* section(const Model& m, uint32_t id) {
  const uint8_t* e = entry(m, id);
  return e != nullptr ? m.blob + le::read_u32(e + 8) : nullptr;
}

bool arena_plan(const fmt::Dims& d, ArenaPlan* p) {
  const uint32_t H = uint32_t(d.image_height), W = uint32_t(d.image_width);
  const uint32_t L = uint32_t(d.tokens()), E = uint32_t(d.d_model), F = uint32_t(d.ffn_dim);
  const uint32_t K = uint32_t(d.keypoints);
  uint32_t o = 0;
  auto take = [&o](uint32_t bytes) { const uint32_t at = o; o += fmt::round16(bytes); return at; };
  // Persistent regions first (cached encodings, conditioning), then the per-step ones, so that
  // everything from the first backbone buffer to the end is one contiguous scratch area.
  uint32_t skips = 0, widest = 0, film = 0;
  const uint32_t Ta = uint32_t(d.action_horizon), Da = uint32_t(d.action_dim);
  for (int32_t l = 0; l < d.unet_levels; ++l) {
    skips += (Ta >> l) * uint32_t(d.down_dims[l]);
    const uint32_t w = (Ta >> l) * 2u * uint32_t(d.down_dims[l]);
    if (w > widest) widest = w;
  }
  for (int32_t r = 0; r < d.res_blocks(); ++r) {
    int32_t in, out, len;
    fmt::unet::res_channels(d, r, &in, &out, &len);
    film += 2u * uint32_t(out);
  }
  p->features = take(uint32_t(d.obs_horizon * d.cameras * d.keypoints) * (E + 8));
  p->cond = take(4 * uint32_t(d.cond_dim()));
  p->stem = take((H / 2) * (W / 2) * uint32_t(d.stage_widths[0]));
  uint32_t largest = 0;
  for (int32_t s = 0; s < d.stages; ++s) {
    const uint32_t a = (H >> (2 + s)) * (W >> (2 + s)) * uint32_t(d.stage_widths[s]);
    if (a > largest) largest = a;
  }
  for (int i = 0; i < 3; ++i) p->act[i] = take(largest);
  const uint32_t tok = take(10 * L * E);
  for (uint32_t i = 0; i < 10; ++i) p->tok[i] = tok + i * L * E;
  p->ffn = take(L * F);
  const uint32_t sc = take(3 * L * L);
  p->probs = sc;               // int16 first: aligned
  p->scores = sc + 2 * L * L;
  p->dec = p->stem;            // the stem output is dead once the backbone has run
  p->x = take(2 * Ta * Da);
  p->eps = take(2 * Ta * Da);
  take(2 * Ta * Da);  // x0 of the formula: the DDIM update runs in place
  const uint32_t act = d.unet_s16 ? 2u : 1u;  // bytes per U-Net activation (model_format.h arena_bytes)
  p->skips = take(act * skips);
  for (int i = 0; i < 6; ++i) p->work[i] = take(act * widest);
  p->film = take(4 * film);
  p->scratch = take(4 * widest);
  p->end = o;
  // What this plan assumes beyond dims_valid (docs/model-format.md, Target notes):
  if (L > 256) return false;                       // pv_s16_s8's exact int32 sum
  if (K > L) return false;                         // decoder scores fit the [L][L] buffers
  if (10 * K * E > fmt::round16((H / 2) * (W / 2) * uint32_t(d.stage_widths[0]))) return false;
  if (H * W * 3 > p->end - p->act[0]) return false;  // the staged int8 image
  if (fmt::is_global_family(d.variant)) {  // global_encoder.cpp's buffers in the (unused) token region
    const uint32_t nk = uint32_t(d.spatial_keypoints);
    if (fmt::round16(nk * L) + fmt::round16(2 * nk * L) + fmt::round16(2 * nk) + fmt::round16(E) > 10 * L * E)
      return false;
    if (nk * L > largest) return false;  // the pool conv output [L][Nk] in a backbone buffer
  }
  return true;
}

ArenaPlan plan_of(const Model& m) {
  ArenaPlan p;
  arena_plan(m.dims, &p);
  return p;
}

namespace {
void norm_params(const Model& m, uint32_t comp, uint32_t layer, int32_t groups, kernels::NormParams* np,
                 kernels::Requant* rq) {
  const int32_t* r = sec_i32(m, comp, layer, fmt::kParams);
  np->in_zero_point = r[0];
  np->groups = groups;
  np->epsilon_n2 = static_cast<int64_t>((static_cast<uint64_t>(static_cast<uint32_t>(r[2])) << 32) |
                                        static_cast<uint32_t>(r[1]));
  np->gamma = reinterpret_cast<const int16_t*>(section(m, fmt::section_id(comp, layer, fmt::kGamma)));
  np->beta = sec_i32(m, comp, layer, fmt::kBias);
  *rq = kernels::Requant{sec_i32(m, comp, layer, fmt::kMult), sec_i32(m, comp, layer, fmt::kShift), 1, r[3], r[4], r[5]};
}
}  // namespace

void norm_layer_s16(const Model& m, uint32_t comp, uint32_t layer, const int8_t* in, int32_t len, int32_t channels,
                    int32_t groups, int16_t* out) {
  kernels::NormParams np;
  kernels::Requant rq;
  norm_params(m, comp, layer, groups, &np, &rq);
  kernels::group_norm_s8_s16(in, len, channels, np, rq, out);
}

void norm_layer_s16_s16(const Model& m, uint32_t comp, uint32_t layer, const int16_t* in, int32_t len,
                        int32_t channels, int32_t groups, int16_t* out) {
  kernels::NormParams np;
  kernels::Requant rq;
  norm_params(m, comp, layer, groups, &np, &rq);
  kernels::group_norm_s16(in, len, channels, np, rq, out);
}

void norm_layer(const Model& m, uint32_t comp, uint32_t layer, const int8_t* in, int32_t len, int32_t channels,
                int32_t groups, int8_t* out) {
  kernels::NormParams np;
  kernels::Requant rq;
  norm_params(m, comp, layer, groups, &np, &rq);
  kernels::group_norm_s8(in, len, channels, np, rq, out);
}

namespace {

bool mult_ok(int32_t m) { return m == 0 || m >= (1 << 30); }  // int32 can't reach 2^31
bool shift_ok(int32_t s, int32_t hi) { return s >= -31 && s <= hi; }
bool range_ok(int32_t lo, int32_t hi, int32_t tmin, int32_t tmax) { return lo <= hi && lo >= tmin && hi <= tmax; }
bool zp8(int32_t z) { return z >= -128 && z <= 127; }

// Section 5 ranges of one section (entry already structurally valid).
bool params_ok(const Model& m, uint32_t id, uint32_t dtype, uint32_t count) {
  const uint32_t role = id & 15u, layer = (id >> 4) & 0xFFFu, comp = id >> 16;
  const uint8_t* data = section(m, id);
  const int32_t* v = reinterpret_cast<const int32_t*>(data);
  auto has = [&](uint32_t r) { return section(m, fmt::section_id(comp, layer, r)) != nullptr; };
  const bool s16_unet = m.dims.unet_s16 != 0 && comp == fmt::kUnet;
  auto bias64 = [&]() {
    const uint8_t* e = entry(m, fmt::section_id(comp, layer, fmt::kBias));
    return e != nullptr && le::read_u32(e + 4) == fmt::kI64;
  };
  if (comp == fmt::kGlobal && layer == fmt::glob::kDdim && role == fmt::kTable) {
    const int64_t* c = reinterpret_cast<const int64_t*>(data);
    const int64_t lim = int64_t(1) << 46;
    for (uint32_t i = 0; i < count; ++i)
      if (c[i] <= -lim || c[i] >= lim) return false;
    return true;
  }
  if (role == fmt::kBias) {  // keeps every int32 accumulator exact (Target notes)
    if (dtype == fmt::kI64) {
      const int64_t* b = reinterpret_cast<const int64_t*>(data);
      for (uint32_t i = 0; i < count; ++i)
        if (b[i] <= -(int64_t(1) << 47) || b[i] >= (int64_t(1) << 47)) return false;
    } else {
      for (uint32_t i = 0; i < count; ++i)
        if (v[i] <= -(1 << 30) || v[i] >= (1 << 30)) return false;
    }
    return true;
  }
  if (role == fmt::kTable && dtype == fmt::kU16) return reinterpret_cast<const uint16_t*>(data)[0] != 0;  // softmax sum > 0
  if (role == fmt::kMult) {
    for (uint32_t i = 0; i < count; ++i)
      if (!mult_ok(v[i])) return false;
    return true;
  }
  if (role == fmt::kShift) {
    const int32_t hi = bias64() ? 14 : 30;
    for (uint32_t i = 0; i < count; ++i)
      if (!shift_ok(v[i], hi)) return false;
    return true;
  }
  if (role != fmt::kParams) return true;
  if (comp == fmt::kGlobal) {
    if (layer == fmt::glob::kStateCond || layer == fmt::glob::kCoordCond)
      return mult_ok(v[0]) && shift_ok(v[1], 30) && zp8(v[2]);
    if (layer == fmt::glob::kMishCond) return zp8(v[0]);
    return true;
  }
  switch (count) {
    case fmt::kConvParams:  // conv / linear (bias present), film (table), pv
      if (has(fmt::kBias)) {
        // The int16 U-Net's convs ignore zero points (symmetric int16): the records must say 0.
        if (s16_unet) return v[0] == 0 && v[1] == 0 && range_ok(v[2], v[3], -32768, 32767);
        const bool s16_out = comp == fmt::kUnet && layer == fmt::unet::tail_base(m.dims) + fmt::unet::kEpsConv;
        return zp8(v[0]) && (s16_out ? range_ok(v[2], v[3], -32768, 32767) && v[1] >= -32768 && v[1] <= 32767
                                     : range_ok(v[2], v[3], -128, 127) && zp8(v[1]));
      }
      if (s16_unet && comp == fmt::kUnet && layer % 16 == fmt::unet::kFilm) return v[0] == 0 && v[3] == 0 && mult_ok(v[1]) && shift_ok(v[2], 30);
      // film_s16_s8 reads an int16 h without a zero point: the record must say 0.
      if (comp == fmt::kUnet && layer % 16 == fmt::unet::kFilm && int32_t(layer / 16) < m.dims.res_blocks() &&
          fmt::unet::mish_wide(m.dims, int32_t(2 * (layer / 16))) && v[0] != 0)
        return false;
      return zp8(v[0]) && mult_ok(v[1]) && shift_ok(v[2], 30) && zp8(v[3]);
    case fmt::kAddParams:
      if (s16_unet)
        return v[0] == 0 && mult_ok(v[1]) && shift_ok(v[2], 30) && v[3] == 0 && mult_ok(v[4]) && shift_ok(v[5], 30) &&
               v[6] >= 0 && v[6] <= 24 && mult_ok(v[7]) && shift_ok(v[8], 30) && v[9] == 0 &&
               range_ok(v[10], v[11], -32768, 32767);
      return zp8(v[0]) && mult_ok(v[1]) && shift_ok(v[2], 30) && zp8(v[3]) && mult_ok(v[4]) && shift_ok(v[5], 30) &&
             v[6] >= 0 && v[6] <= 24 && mult_ok(v[7]) && shift_ok(v[8], 30) && zp8(v[9]) &&
             range_ok(v[10], v[11], -128, 127);
    case fmt::kNormParams: {
      const int64_t eps = int64_t((uint64_t(uint32_t(v[2])) << 32) | uint32_t(v[1]));
      bool s16_out = s16_unet;  // an int16 GroupNorm output of the U-Net: zero point 0, int16 range
      if (s16_unet && v[0] != 0) return false;
      if (comp == fmt::kUnet && !s16_unet)
        for (int32_t i = 0; i < fmt::unet::norm_chains(m.dims); ++i)
          if (fmt::unet::norm_chain_layer(m.dims, i) == layer) s16_out = fmt::unet::norm_wide(m.dims, i);
      return zp8(v[0]) && eps >= 0 && eps < (int64_t(1) << 48) &&
             (s16_out ? v[3] == 0 && range_ok(v[4], v[5], -32768, 32767) : zp8(v[3]) && range_ok(v[4], v[5], -128, 127));
    }
    case fmt::kScoresParams: return zp8(v[0]) && zp8(v[1]) && mult_ok(v[2]) && shift_ok(v[3], 30) && zp8(v[4]);
    case fmt::kConcatParams:
      if (s16_unet) return v[0] == 0 && mult_ok(v[1]) && shift_ok(v[2], 30) && v[3] == 0 && mult_ok(v[4]) && shift_ok(v[5], 30) && v[6] == 0;
      return zp8(v[0]) && mult_ok(v[1]) && shift_ok(v[2], 30) && zp8(v[3]) && mult_ok(v[4]) && shift_ok(v[5], 30) &&
             zp8(v[6]);
    case fmt::kHeadParams: return zp8(v[0]);  // head in_zp, override zp_f
    case fmt::kExpectParams: return mult_ok(v[0]) && shift_ok(v[1], 30) && zp8(v[2]);  // dp spatial softmax
    default: return true;
  }
}

}  // namespace
}  // namespace detail

size_t model_arena_size(const uint8_t* blob, size_t size) {
  if (blob == nullptr || size < 28 || le::read_u32(blob) != fmt::kMagic) return 0;
  const int32_t a = le::read_i32(blob + fmt::off::kArenaBytes);
  return a > 0 ? size_t(a) : 0;
}

Status model_init(Model* model, const uint8_t* blob, size_t size, uint8_t* arena, size_t arena_size) {
  if (model == nullptr) return kErrNullPointer;
  model->magic = 0;
  if (blob == nullptr || arena == nullptr) return kErrNullPointer;
  if ((reinterpret_cast<uintptr_t>(blob) & 15u) || (reinterpret_cast<uintptr_t>(arena) & 15u)) return kErrMisaligned;
  // Truncation first, so that a short read is reported as such.
  if (size < 16) return kErrBlobTruncated;
  const uint32_t blob_bytes = le::read_u32(blob + fmt::off::kBlobBytes);
  if (size < blob_bytes || blob_bytes < fmt::kHeaderBytes) return kErrBlobTruncated;
  const int32_t count = le::read_i32(blob + fmt::off::kSectionCount);
  const uint64_t table_end = uint64_t(fmt::kHeaderBytes) + fmt::kSectionEntryBytes * uint64_t(count < 0 ? 0 : count);
  if (uint64_t(blob_bytes) < table_end) return kErrBlobTruncated;
  if (le::read_u32(blob + fmt::off::kMagic) != fmt::kMagic) return kErrBlobBadMagic;
  const uint32_t version = le::read_u32(blob + fmt::off::kVersion);
  if (version < fmt::kMinVersion || version > fmt::kVersion) return kErrBlobBadVersion;
  if (crc32(blob + fmt::kCrcStart, blob_bytes - fmt::kCrcStart) != le::read_u32(blob + fmt::off::kCrc))
    return kErrBlobCrcMismatch;

  if (le::read_i32(blob + fmt::off::kHeaderBytes) != int32_t(fmt::kHeaderBytes)) return kErrBlobMalformed;
  const fmt::Dims dims = fmt::read_dims(blob);
  if (!fmt::dims_valid(dims)) return kErrBlobMalformed;
  if (version < 4 && dims.unet_s16 != 0) return kErrBlobMalformed;  // v3 has no int16 U-Net
  int32_t listed = 0;
  fmt::for_each_section(dims, [&listed](uint32_t, uint32_t, uint32_t) { ++listed; });
  if (count != listed) return kErrBlobMalformed;
  bool ok = true;
  int32_t index = 0;
  uint64_t prev_end = table_end;
  fmt::for_each_section(dims, [&](uint32_t id, uint32_t dtype, uint32_t n) {
    const uint8_t* e = blob + fmt::kHeaderBytes + fmt::kSectionEntryBytes * uint32_t(index++);
    if (!ok) return;
    const uint32_t off = le::read_u32(e + 8), bytes = le::read_u32(e + 12);
    if (le::read_u32(e) != id || le::read_u32(e + 4) != dtype || uint64_t(bytes) != uint64_t(n) * fmt::dtype_bytes(dtype) ||
        off % fmt::kAlign != 0 || off < prev_end || uint64_t(off) + bytes > blob_bytes) {
      ok = false;
      return;
    }
    prev_end = uint64_t(off) + bytes;
  });
  if (!ok) return kErrBlobMalformed;
  if (le::read_i32(blob + fmt::off::kArenaBytes) != int32_t(fmt::arena_bytes(dims))) return kErrBlobMalformed;
  detail::ArenaPlan plan;
  if (!detail::arena_plan(dims, &plan) || plan.end > fmt::arena_bytes(dims)) return kErrBlobMalformed;

  Model m;
  m.blob = blob;
  m.blob_bytes = blob_bytes;
  m.section_count = uint32_t(count);
  m.dims = dims;
  m.arena = arena;
  m.arena_size = arena_size;
  m.magic = 0;
  fmt::for_each_section(dims, [&](uint32_t id, uint32_t dtype, uint32_t n) {
    if (ok && !detail::params_ok(m, id, dtype, n)) ok = false;
  });
  if (!ok) return kErrBlobMalformed;
  if (arena_size < fmt::arena_bytes(dims)) return kErrBufferTooSmall;
  m.magic = detail::kModelMagic;
  *model = m;
  return kOk;
}

}  // namespace dpga
