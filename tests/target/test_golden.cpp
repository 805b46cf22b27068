// Bit-exactness against the host integer reference: the golden episodes of tests/golden
// (`dpga golden`, made by host/quant/int_policy.cpp from independent references of the network
// and the tracker) replayed call by call through the public API — policy_reset with the clicks,
// then policy_track / policy_observe / policy_step — comparing every output: tracked positions,
// track statuses, predicted keypoints (unit and pixels), features, the U-Net's eps at every DDIM
// step, the final sample and the actions. The model and the golden file are linked into the
// binary (.incbin), so the same test runs natively, under qemu-user and bare metal. It ends with
// one CRC of every output, printed so the cross runs can be compared by eye as well.
#include <string.h>

#include "dpga/dpga.h"
#include "dpga_shared/crc32.h"
#include "dpga_shared/little_endian.h"
#include "harness.h"

#ifndef DPGA_GOLDEN_MODEL
#error "DPGA_GOLDEN_MODEL (path of the .dpga) must be defined by the build"
#endif

// Embeds a file as a 16-byte aligned read-only array: sym[] .. sym_end.
#define DPGA_EMBED(sym, path)                                                                        \
  __asm__(".section .rodata\n.balign 16\n.global " #sym "\n" #sym ":\n.incbin \"" path "\"\n.global " #sym \
          "_end\n" #sym "_end:\n.byte 0\n.balign 4\n.previous\n")
DPGA_EMBED(dpga_golden_model, DPGA_GOLDEN_MODEL);
DPGA_EMBED(dpga_golden_vectors, DPGA_GOLDEN_VECTORS);
extern "C" const uint8_t dpga_golden_model[], dpga_golden_model_end[];
extern "C" const uint8_t dpga_golden_vectors[], dpga_golden_vectors_end[];

namespace {

using namespace dpga;
namespace h = dpga::harness;

// Golden container (tests/golden/README.md): "DGOLDEN1" | u32 count | records | u32 CRC.
struct Record {
  const uint8_t* data = nullptr;
  uint32_t dtype = 0, count = 0;
};

uint32_t dtype_bytes(uint32_t t) { return t == 1 || t == 2 ? 1 : t == 3 || t == 4 ? 2 : t == 5 ? 4 : t == 6 ? 8 : 0; }

const uint8_t* g_vec = nullptr;
size_t g_vec_size = 0;

bool name_is(const uint8_t* p, uint32_t len, const char* want) {
  uint32_t i = 0;
  for (; i < len; ++i)
    if (want[i] == 0 || want[i] != char(p[i])) return false;
  return want[i] == 0;
}

// Linear scan (a few hundred records): returns count 0 and data null when missing.
Record find(const char* name) {
  Record r;
  if (g_vec_size < 16) return r;
  size_t p = 12;
  const uint32_t n = le::read_u32(g_vec + 8);
  for (uint32_t i = 0; i < n && p + 2 <= g_vec_size - 4; ++i) {
    const uint32_t len = le::read_u16(g_vec + p);
    const uint8_t* nm = g_vec + p + 2;
    p += 2 + len;
    const uint32_t dtype = le::read_u32(g_vec + p), count = le::read_u32(g_vec + p + 4);
    p += 8;
    const size_t bytes = size_t(count) * dtype_bytes(dtype);
    if (p + bytes > g_vec_size - 4) return r;
    if (name_is(nm, len, name)) {
      r.data = g_vec + p;
      r.dtype = dtype;
      r.count = count;
      return r;
    }
    p += bytes;
  }
  return r;
}

int64_t value(const Record& r, uint32_t i) {
  const uint8_t* q = r.data + size_t(i) * dtype_bytes(r.dtype);
  switch (r.dtype) {
    case 1: return int8_t(q[0]);
    case 2: return q[0];
    case 3: return le::read_i16(q);
    case 4: return le::read_u16(q);
    case 5: return le::read_i32(q);
    default: return le::read_i64(q);
  }
}

// Small decimal formatting into a name buffer ("ep3/c05/eps7").
void append(char* buf, const char* s) {
  size_t n = strlen(buf);
  while (*s) buf[n++] = *s++;
  buf[n] = 0;
}
void append_u(char* buf, uint32_t v, int min_digits) {
  char t[12];
  int n = 0;
  do { t[n++] = char('0' + v % 10u); v /= 10u; } while (v != 0 || n < min_digits);
  size_t m = strlen(buf);
  while (n > 0) buf[m++] = t[--n];
  buf[m] = 0;
}
void call_name(char* buf, int32_t e, int32_t j, const char* leaf) {
  buf[0] = 0;
  append(buf, "ep");
  append_u(buf, uint32_t(e), 1);
  append(buf, "/c");
  append_u(buf, uint32_t(j), 2);
  append(buf, "/");
  append(buf, leaf);
}

uint32_t g_hash = 0;
uint32_t g_mismatches = 0;  // records that differ (each printed once)
uint32_t g_compared = 0;

// Compares `count` values of `got` (element size `bytes`, signed unless `is_unsigned`) with a
// golden record; prints the first differing index.
template <typename T>
void compare(const char* name, const T* got, uint32_t count) {
  g_hash = crc32_update(g_hash, got, sizeof(T) * count);
  const Record r = find(name);
  ++g_compared;
  bool ok = r.data != nullptr && r.count == count;
  uint32_t bad = 0;
  for (uint32_t i = 0; ok && i < count; ++i)
    if (int64_t(got[i]) != value(r, i)) ok = false, bad = i;
  if (!ok) {
    ++g_mismatches;
    h::print("MISMATCH ");
    h::print(name);
    if (r.data == nullptr || r.count != count) {
      h::print(" (record missing or of another length)\n");
    } else {
      h::print(" at ");
      h::print_u32(bad);
      h::print(": got ");
      h::print_i64(int64_t(got[bad]));
      h::print(", want ");
      h::print_i64(value(r, bad));
      h::print("\n");
    }
  }
  h::check(ok, name, __FILE__, __LINE__);
}

constexpr uint32_t kArenaCapacity = 512 * 1024;
constexpr uint32_t kGuard = 64;
alignas(16) uint8_t g_arena[kArenaCapacity + kGuard];
alignas(16) uint8_t g_trackers[256 * 1024];

struct Buffers {
  int32_t actions[64 * 32];
  int16_t sample[64 * 32];
  int32_t kp_unit[fmt::kMaxCameras * fmt::kMaxKeypoints * 2], kp_px[fmt::kMaxCameras * fmt::kMaxKeypoints * 2];
  int8_t features[fmt::kMaxCameras * fmt::kMaxKeypoints * 512];
  TrackPoint tracked[fmt::kMaxCameras * fmt::kMaxKeypoints];
  uint8_t status[fmt::kMaxCameras * fmt::kMaxKeypoints];
  int32_t lost[fmt::kMaxCameras * fmt::kMaxKeypoints];
  int16_t eps[fmt::kMaxDdimSteps * 64 * 32];
};
Buffers g_out;

void run() {
  const uint8_t* blob = dpga_golden_model;
  const size_t blob_size = size_t(dpga_golden_model_end - dpga_golden_model);
  g_vec = dpga_golden_vectors;
  g_vec_size = size_t(dpga_golden_vectors_end - dpga_golden_vectors);
  DPGA_CHECK(g_vec_size > 16 && memcmp(g_vec, "DGOLDEN1", 8) == 0);
  DPGA_CHECK_EQ(crc32(g_vec, g_vec_size - 4), le::read_u32(g_vec + g_vec_size - 4));
  // The vectors belong to this model.
  DPGA_CHECK_EQ(value(find("model/bytes"), 0), int64_t(blob_size));
  DPGA_CHECK_EQ(value(find("model/crc32"), 0), int64_t(crc32(blob, blob_size)));
  if (h::counts().failed != 0) return;

  Model model;
  const size_t arena_size = model_arena_size(blob, blob_size);
  DPGA_CHECK(arena_size > 0 && arena_size <= kArenaCapacity);
  if (arena_size == 0 || arena_size > kArenaCapacity) return;
  memset(g_arena, 0xA5, sizeof g_arena);
  DPGA_CHECK_EQ(model_init(&model, blob, blob_size, g_arena, arena_size), kOk);
  Policy policy;
  DPGA_CHECK(policy_tracker_buffer_size(&model) <= sizeof g_trackers);
  DPGA_CHECK_EQ(policy_init(&policy, &model, g_trackers, sizeof g_trackers), kOk);
  if (h::counts().failed != 0) return;
  const fmt::Dims& d = model.dims;
  const int32_t CK = d.cameras * d.keypoints, TaDa = d.action_horizon * d.action_dim;
  const uint32_t image_bytes = uint32_t(d.image_width * d.image_height * 3);

  const int32_t episodes = int32_t(value(find("meta/episodes"), 0));
  DPGA_CHECK(episodes >= 1);
  int32_t steps = 0;
  char name[64];
  for (int32_t e = 0; e < episodes; ++e) {
    char p[64] = "ep";
    append_u(p, uint32_t(e), 1);
    append(p, "/");
    auto rec = [&](const char* leaf) {
      name[0] = 0;
      append(name, p);
      append(name, leaf);
      return find(name);
    };
    const Record ids = rec("frame_ids"), calls = rec("calls"), states = rec("state_q16"), seeds = rec("seeds"),
                 clicks = rec("clicks");
    const bool shaped = ids.count > 0 && calls.count == ids.count && seeds.count == ids.count &&
                        states.count == ids.count * uint32_t(d.state_dim) && clicks.count % 4 == 0;
    DPGA_CHECK(shaped);
    if (!shaped) return;
    KeypointOverride ov[fmt::kMaxCameras * fmt::kMaxKeypoints];
    const int32_t n_clicks = int32_t(clicks.count / 4);
    for (int32_t i = 0; i < n_clicks && i < CK; ++i) {
      ov[i].camera = int32_t(value(clicks, uint32_t(4 * i)));
      ov[i].keypoint = int32_t(value(clicks, uint32_t(4 * i + 1)));
      ov[i].px.x = int32_t(value(clicks, uint32_t(4 * i + 2)));
      ov[i].px.y = int32_t(value(clicks, uint32_t(4 * i + 3)));
    }
    // The episode's track-loss rule (optional record; absent = the default).
    const Record rule_rec = rec("track_loss_rule");
    TrackLossRule rule = policy_default_track_loss_rule();
    if (rule_rec.data != nullptr) {
      DPGA_CHECK_EQ(rule_rec.count, 3u);
      if (rule_rec.count != 3) return;
      rule.release = int32_t(value(rule_rec, 0));
      rule.template_side = int32_t(value(rule_rec, 1));
      rule.min_ncc_q15 = int32_t(value(rule_rec, 2));
    }
    DPGA_CHECK_EQ(policy_set_track_loss_rule(&policy, rule), kOk);
    DPGA_CHECK_EQ(policy_reset(&policy, ov, n_clicks), kOk);
    for (uint32_t j = 0; j < calls.count; ++j) {
      // The frame from the pool, per camera (the pool stores [C][H][W][3]).
      char fname[64] = "frame";
      append_u(fname, uint32_t(value(ids, j)), 1);
      append(fname, "/image");
      const Record img = find(fname);
      DPGA_CHECK_EQ(img.count, image_bytes * uint32_t(d.cameras));
      if (img.count != image_bytes * uint32_t(d.cameras)) return;
      const uint8_t* rgb[fmt::kMaxCameras];
      for (int32_t c = 0; c < d.cameras; ++c) rgb[c] = img.data + uint32_t(c) * image_bytes;
      int32_t state[32];
      for (int32_t i = 0; i < d.state_dim; ++i) state[i] = int32_t(value(states, j * uint32_t(d.state_dim) + uint32_t(i)));
      const uint8_t call = uint8_t(value(calls, j));
      PolicyInput in{rgb, state, uint64_t(value(seeds, j))};
      PolicyOutput out{};
      out.actions = g_out.actions;
      out.sample = g_out.sample;
      out.keypoints_unit = g_out.kp_unit;
      out.keypoints_px = g_out.kp_px;
      out.features = g_out.features;
      out.tracked_px = g_out.tracked;
      out.track_status = g_out.status;
      out.eps_trace = g_out.eps;
      Status s = kOk;
      if (call == 0) s = policy_track(&policy, rgb, g_out.tracked, g_out.status);
      else if (call == 1) s = policy_observe(&policy, in, &out);
      else s = policy_step(&policy, in, &out);
      DPGA_CHECK_EQ(s, kOk);
      int32_t px[fmt::kMaxCameras * fmt::kMaxKeypoints * 2];
      for (int32_t i = 0; i < CK; ++i) {
        px[2 * i] = g_out.tracked[i].x, px[2 * i + 1] = g_out.tracked[i].y;
        g_out.lost[i] = policy.lost_count[i / d.keypoints][i % d.keypoints];
      }
      call_name(name, e, int32_t(j), "tracked_px_q16");
      compare(name, px, uint32_t(2 * CK));
      call_name(name, e, int32_t(j), "track_status");
      compare(name, g_out.status, uint32_t(CK));
      call_name(name, e, int32_t(j), "lost_count");
      compare(name, g_out.lost, uint32_t(CK));
      if (call == 0) continue;
      if (!fmt::is_global_family(d.variant)) {  // the dp family predicts no keypoints
        call_name(name, e, int32_t(j), "keypoints_unit_q16");
        compare(name, g_out.kp_unit, uint32_t(2 * CK));
        call_name(name, e, int32_t(j), "keypoints_px_q16");
        compare(name, g_out.kp_px, uint32_t(2 * CK));
      }
      call_name(name, e, int32_t(j), "features");  // dp family: g [C][E]
      compare(name, g_out.features, uint32_t(d.cameras * d.cond_vectors() * d.d_model));
      if (call != 2) continue;
      ++steps;
      for (int32_t k = 0; k < d.ddim_steps; ++k) {
        char leaf[64] = "eps";
        append_u(leaf, uint32_t(k), 1);
        call_name(name, e, int32_t(j), leaf);
        compare(name, g_out.eps + k * TaDa, uint32_t(TaDa));
      }
      char last[64] = "x";
      append_u(last, uint32_t(d.ddim_steps - 1), 1);
      call_name(name, e, int32_t(j), last);
      compare(name, g_out.sample, uint32_t(TaDa));
      call_name(name, e, int32_t(j), "actions_q16");
      compare(name, g_out.actions, uint32_t(TaDa));
    }
  }
  DPGA_CHECK_EQ(steps, value(find("meta/steps"), 0));
  DPGA_CHECK(steps >= 20);
  // Nothing beyond the arena was written by any call.
  bool guard_ok = true;
  for (uint32_t i = 0; i < kGuard; ++i) guard_ok = guard_ok && g_arena[arena_size + i] == 0xA5;
  DPGA_CHECK(guard_ok);
  h::print("golden: ");
  h::print_u32(uint32_t(episodes));
  h::print(" episodes, ");
  h::print_u32(uint32_t(steps));
  h::print(" policy steps, ");
  h::print_u32(g_compared);
  h::print(" records compared, ");
  h::print_u32(g_mismatches);
  h::print(" mismatches\n");
  h::print("golden output crc32 = ");
  h::print_hex32(g_hash);
  h::print("\n");
}

}  // namespace

int main() {
  run();
  return h::finish();
}
