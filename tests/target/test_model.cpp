// Model loader and policy step on random-weight blobs (random_model.h) until the quantizer's
// golden cases exist: loader statuses in the specified order, arena refusal, guard bytes after
// the arena, determinism, overrides (incl. clicks outside the image), tracker hand-off, the
// coord variant, extreme proprioception, and one hash of all outputs that must be the same on
// every architecture (x86-64 value committed; --print on Linux prints it).
#include <string.h>

#include "dpga/dpga.h"
#include "dpga_shared/crc32.h"
#include "dpga_shared/little_endian.h"
#include "harness.h"
#include "random_model.h"

namespace {

using namespace dpga;
namespace h = dpga::harness;

constexpr uint32_t kBlobCapacity = 160 * 1024;
constexpr uint32_t kArenaCapacity = 96 * 1024;
constexpr uint32_t kGuard = 64;
alignas(16) uint8_t g_blob[kBlobCapacity];
alignas(16) uint8_t g_copy[kBlobCapacity];
alignas(16) uint8_t g_arena[kArenaCapacity + kGuard];
uint8_t g_tracker[64 * 1024];
using harness::hash_bytes;

constexpr int32_t kW = 32, kH = 24;
uint8_t g_rgb[kW * kH * 3];

// A textured frame shifted by (dx, dy) pixels (so the tracker has something to follow).
void make_frame(int32_t dx, int32_t dy, uint32_t salt) {
  for (int32_t y = 0; y < kH; ++y)
    for (int32_t x = 0; x < kW; ++x) {
      const int32_t u = x - dx, v = y - dy;
      const int32_t t = ((u * 37 + v * 11) ^ (u * v)) & 255;
      uint8_t* p = g_rgb + 3 * (y * kW + x);
      p[0] = uint8_t(t);
      p[1] = uint8_t((t * 3 + int32_t(salt)) & 255);
      p[2] = uint8_t(255 - t / 2);
    }
}

struct Outputs {
  int32_t actions[8 * 3];
  int16_t sample[8 * 3];
  int32_t kp_unit[2 * 2], kp_px[2 * 2];
  int8_t features[2 * 16];
  TrackPoint tracked[2];
  uint8_t status[2];
  int16_t eps[3 * 8 * 3];
};

PolicyOutput wire(Outputs* o) {
  PolicyOutput out;
  out.actions = o->actions; out.sample = o->sample; out.keypoints_unit = o->kp_unit; out.keypoints_px = o->kp_px;
  out.features = o->features; out.tracked_px = o->tracked; out.track_status = o->status; out.eps_trace = o->eps;
  return out;
}

void hash_outputs(const Outputs& o) {
  hash_bytes(o.actions, sizeof o.actions);
  hash_bytes(o.sample, sizeof o.sample);
  hash_bytes(o.kp_unit, sizeof o.kp_unit);
  hash_bytes(o.kp_px, sizeof o.kp_px);
  hash_bytes(o.features, sizeof o.features);
  hash_bytes(o.tracked, sizeof o.tracked);
  hash_bytes(o.status, sizeof o.status);
  hash_bytes(o.eps, sizeof o.eps);
}

uint32_t blob_size = 0;

void test_loader_statuses() {
  const fmt::Dims d = test::tiny_dims(fmt::kVariantDefault);
  blob_size = test::build_random_blob(d, 7, g_blob, kBlobCapacity);
  DPGA_CHECK(blob_size > 0);
  const uint32_t arena = fmt::arena_bytes(d);
  DPGA_CHECK(arena <= kArenaCapacity);
  DPGA_CHECK_EQ(model_arena_size(g_blob, blob_size), arena);
  Model m;
  DPGA_CHECK_EQ(model_init(&m, g_blob, blob_size, g_arena, arena), kOk);
  DPGA_CHECK_EQ(model_init(&m, g_blob, blob_size, g_arena, arena - 1), kErrBufferTooSmall);
  DPGA_CHECK_EQ(model_init(nullptr, g_blob, blob_size, g_arena, arena), kErrNullPointer);
  DPGA_CHECK_EQ(model_init(&m, g_blob + 1, blob_size - 1, g_arena, arena), kErrMisaligned);
  DPGA_CHECK_EQ(model_init(&m, g_blob, blob_size, g_arena + 4, arena), kErrMisaligned);
  // Truncated: every short length class.
  DPGA_CHECK_EQ(model_init(&m, g_blob, 15, g_arena, arena), kErrBlobTruncated);
  DPGA_CHECK_EQ(model_init(&m, g_blob, blob_size - 1, g_arena, arena), kErrBlobTruncated);
  DPGA_CHECK_EQ(model_init(&m, g_blob, 1024, g_arena, arena), kErrBlobTruncated);
  auto edited = [&](uint32_t off, uint32_t value, bool fix) {
    memcpy(g_copy, g_blob, blob_size);
    le::write_u32(g_copy + off, value);
    if (fix) test::fix_crc(g_copy);
    return model_init(&m, g_copy, blob_size, g_arena, arena);
  };
  DPGA_CHECK_EQ(edited(fmt::off::kMagic, 0x41475045u, false), kErrBlobBadMagic);
  DPGA_CHECK_EQ(edited(fmt::off::kVersion, fmt::kVersion + 1, false), kErrBlobBadVersion);
  DPGA_CHECK_EQ(edited(fmt::off::kVersion, fmt::kMinVersion - 1, false), kErrBlobBadVersion);  // an older blob
  DPGA_CHECK_EQ(edited(fmt::off::kVersion, 0, false), kErrBlobBadVersion);
  // A spatial-softmax size in a keypoint model is malformed.
  DPGA_CHECK_EQ(edited(fmt::off::kSpatialKeypoints, 32, true), kErrBlobMalformed);
  DPGA_CHECK_EQ(edited(blob_size - 4, le::read_u32(g_blob + blob_size - 4) ^ 1u, false), kErrBlobCrcMismatch);
  DPGA_CHECK_EQ(edited(fmt::off::kHeaderBytes, 1025, true), kErrBlobMalformed);
  DPGA_CHECK_EQ(edited(fmt::off::kArenaBytes, arena - 16, true), kErrBlobMalformed);
  DPGA_CHECK_EQ(edited(fmt::off::kDModel, 17, true), kErrBlobMalformed);
  DPGA_CHECK_EQ(edited(fmt::off::kBlobBytes, blob_size - 16, false), kErrBlobCrcMismatch);
  // Section table entries: id, dtype, offset misaligned, overlap, past the end.
  const uint32_t e0 = fmt::kHeaderBytes;
  DPGA_CHECK_EQ(edited(e0, le::read_u32(g_blob + e0) + 1, true), kErrBlobMalformed);
  DPGA_CHECK_EQ(edited(e0 + 4, 6, true), kErrBlobMalformed);
  DPGA_CHECK_EQ(edited(e0 + 8, le::read_u32(g_blob + e0 + 8) + 4, true), kErrBlobMalformed);
  DPGA_CHECK_EQ(edited(e0 + 16 + 8, le::read_u32(g_blob + e0 + 8), true), kErrBlobMalformed);
  DPGA_CHECK_EQ(edited(e0 + 8, blob_size, true), kErrBlobMalformed);
  // Parameter ranges (section 5): a multiplier, a shift, an inverted activation range, a DDIM
  // coefficient and the add's left shift.
  Model ok;
  DPGA_CHECK_EQ(model_init(&ok, g_blob, blob_size, g_arena, arena), kOk);
  auto sec_off = [&](uint32_t id) {
    for (uint32_t i = 0; i < ok.section_count; ++i)
      if (le::read_u32(g_blob + e0 + 16 * i) == id) return le::read_u32(g_blob + e0 + 16 * i + 8);
    return uint32_t(0);
  };
  const uint32_t stem = fmt::enc::kStem;
  DPGA_CHECK_EQ(edited(sec_off(fmt::section_id(1, stem, fmt::kMult)), (1u << 30) - 1, true), kErrBlobMalformed);
  DPGA_CHECK_EQ(edited(sec_off(fmt::section_id(1, stem, fmt::kShift)), 31, true), kErrBlobMalformed);
  DPGA_CHECK_EQ(edited(sec_off(fmt::section_id(fmt::kUnet, 0, fmt::kShift)), 15, true), kErrBlobMalformed);  // requantize64
  DPGA_CHECK_EQ(edited(sec_off(fmt::section_id(1, stem, fmt::kParams)) + 8, 127, true) == kOk ? 1 : 0, 1);
  DPGA_CHECK_EQ(edited(sec_off(fmt::section_id(1, stem, fmt::kParams)) + 12, uint32_t(-128 - 1), true), kErrBlobMalformed);
  DPGA_CHECK_EQ(edited(sec_off(fmt::section_id(fmt::kGlobal, fmt::glob::kDdim, fmt::kTable)) + 4, 1u << 14, true),
                kErrBlobMalformed);
  DPGA_CHECK_EQ(edited(sec_off(fmt::section_id(1, fmt::enc::block_base(0) + fmt::enc::kBlockAdd, fmt::kParams)) + 24, 25, true),
                kErrBlobMalformed);
}

void test_policy() {
  const fmt::Dims d = test::tiny_dims(fmt::kVariantDefault);
  const uint32_t arena = fmt::arena_bytes(d);
  Model m;
  memset(g_arena, 0xA5, sizeof g_arena);
  DPGA_CHECK_EQ(model_init(&m, g_blob, blob_size, g_arena, arena), kOk);
  Policy pol;
  DPGA_CHECK(policy_tracker_buffer_size(&m) <= sizeof g_tracker);
  DPGA_CHECK_EQ(policy_init(&pol, &m, g_tracker, policy_tracker_buffer_size(&m) - 1), kErrBufferTooSmall);
  DPGA_CHECK_EQ(policy_init(&pol, &m, g_tracker, sizeof g_tracker), kOk);
  int32_t state[4] = {1 << 16, -(1 << 15), 3 << 14, 0};
  const uint8_t* frames[1] = {g_rgb};
  PolicyInput in{frames, state, 42};
  Outputs a, b;
  memset(&a, 0, sizeof a);
  memset(&b, 0, sizeof b);
  PolicyOutput oa = wire(&a), ob = wire(&b);
  // Two episodes with the same inputs give the same outputs.
  for (int rep = 0; rep < 2; ++rep) {
    Outputs& o = rep ? b : a;
    PolicyOutput& po = rep ? ob : oa;
    DPGA_CHECK_EQ(policy_reset(&pol, nullptr, 0), kOk);
    make_frame(0, 0, 1);
    DPGA_CHECK_EQ(policy_step(&pol, in, &po), kOk);
    make_frame(1, 0, 1);
    DPGA_CHECK_EQ(policy_step(&pol, in, &po), kOk);
    (void)o;
  }
  DPGA_CHECK(memcmp(&a, &b, sizeof a) == 0);
  hash_outputs(a);
#if defined(DPGA_TEST_DUMP)
  for (int i = 0; i < 24; ++i) { h::print_i64(a.eps[i]); h::print(" "); } h::print("| eps0\n");
  for (int i = 0; i < 24; ++i) { h::print_i64(a.sample[i]); h::print(" "); } h::print("| sample\n");
  for (int i = 0; i < 32; ++i) { h::print_i64(a.features[i]); h::print(" "); } h::print("| f\n");
  for (int i = 0; i < 4; ++i) { h::print_i64(a.kp_unit[i]); h::print(" "); } h::print("| kp\n");
#endif
  bool guard_ok = true;
  for (uint32_t i = arena; i < arena + kGuard; ++i) guard_ok = guard_ok && g_arena[i] == 0xA5;
  DPGA_CHECK(guard_ok);
  // The sample is not trivially saturated: some spread in eps and actions.
  int32_t distinct = 0;
  for (int i = 1; i < 24; ++i) distinct += a.sample[i] != a.sample[0];
  DPGA_CHECK(distinct > 10);
  // Another seed changes the actions, not the keypoints.
  in.seed = 43;
  DPGA_CHECK_EQ(policy_reset(&pol, nullptr, 0), kOk);
  make_frame(0, 0, 1);
  policy_step(&pol, in, &ob);
  make_frame(1, 0, 1);
  policy_step(&pol, in, &ob);
  DPGA_CHECK(memcmp(a.actions, b.actions, sizeof a.actions) != 0);
  DPGA_CHECK(memcmp(a.kp_unit, b.kp_unit, sizeof a.kp_unit) == 0);
  // Overrides: keypoint 0 (dynamic) clicked at (10, 12) px follows the image moving right by 1
  // px per frame; keypoint 1 (static) clicked outside the image saturates to the border.
  in.seed = 42;
  const KeypointOverride ov[2] = {{0, 0, {10 << 16, 12 << 16}}, {0, 1, {-5 * 65536, 100 << 16}}};
  DPGA_CHECK_EQ(policy_reset(&pol, ov, 2), kOk);
  make_frame(0, 0, 1);
  DPGA_CHECK_EQ(policy_step(&pol, in, &ob), kOk);
  DPGA_CHECK_EQ(b.tracked[1].x, 0);
  DPGA_CHECK_EQ(b.tracked[1].y, (kH - 1) << 16);
  DPGA_CHECK_EQ(b.tracked[0].x, 10 << 16);
  make_frame(1, 0, 1);
  DPGA_CHECK_EQ(policy_step(&pol, in, &ob), kOk);
  DPGA_CHECK_EQ(b.status[0], kTrackOk);
  DPGA_CHECK(b.tracked[0].x > (10 << 16) + (1 << 15) && b.tracked[0].x < (11 << 16) + (1 << 15));
  DPGA_CHECK_EQ(b.tracked[1].x, 0);  // static: not tracked
  DPGA_CHECK(memcmp(a.kp_unit, b.kp_unit, sizeof a.kp_unit) == 0);  // predictions unchanged
  DPGA_CHECK(memcmp(a.sample, b.sample, sizeof a.sample) != 0);     // conditioning changed
  hash_outputs(b);
  // A lost track (a flat frame: no texture) keeps the override at its last position, reports the
  // status and counts it; policy_track on the next textured frame tracks on from there.
  {
    const TrackPoint before = b.tracked[0];
    memset(g_rgb, 90, sizeof g_rgb);
    TrackPoint tp[2];
    uint8_t ts[2];
    DPGA_CHECK_EQ(policy_track(&pol, frames, tp, ts), kOk);
    DPGA_CHECK(ts[0] != kTrackOk);
    DPGA_CHECK_EQ(tp[0].x, before.x);
    DPGA_CHECK_EQ(tp[0].y, before.y);
    DPGA_CHECK_EQ(pol.lost_count[0][0], 1);
    DPGA_CHECK_EQ(pol.overridden[0][0], 1);
    make_frame(1, 0, 1);
    DPGA_CHECK_EQ(policy_track(&pol, frames, tp, ts), kOk);
    DPGA_CHECK_EQ(tp[1].x, 0);  // the static one never moves
    // policy_observe encodes without sampling: the actions buffer is left alone.
    Outputs o;
    memset(&o, 0x5a, sizeof o);
    PolicyOutput oo = wire(&o);
    DPGA_CHECK_EQ(policy_observe(&pol, in, &oo), kOk);
    DPGA_CHECK_EQ(o.actions[0], 0x5a5a5a5a);
    DPGA_CHECK(memcmp(o.kp_unit, a.kp_unit, sizeof o.kp_unit) == 0);  // the same frame's prediction
    DPGA_CHECK_EQ(policy_observe(&pol, in, nullptr), kOk);
    DPGA_CHECK_EQ(policy_track(nullptr, frames, tp, ts), kErrNullPointer);
  }
  // Extreme proprioception saturates to a defined result (and is deterministic).
  int32_t extreme[4] = {INT32_MAX, INT32_MIN, INT32_MAX, INT32_MIN};
  PolicyInput ein{frames, extreme, 5};
  DPGA_CHECK_EQ(policy_reset(&pol, nullptr, 0), kOk);
  DPGA_CHECK_EQ(policy_step(&pol, ein, &oa), kOk);
  hash_outputs(a);
  // Bad arguments.
  DPGA_CHECK_EQ(policy_reset(&pol, ov, -1), kErrInvalidArgument);
  const KeypointOverride bad = {0, 2, {0, 0}};
  DPGA_CHECK_EQ(policy_reset(&pol, &bad, 1), kErrInvalidArgument);
  PolicyInput nin{nullptr, state, 1};
  DPGA_CHECK_EQ(policy_step(&pol, nin, &oa), kErrNullPointer);
  guard_ok = true;
  for (uint32_t i = arena; i < arena + kGuard; ++i) guard_ok = guard_ok && g_arena[i] == 0xA5;
  DPGA_CHECK(guard_ok);
}

// The track-loss rule (docs/fixed-point.md 6.1): argument checks, the rule is the episode's
// (taken at reset), a releasing rule ends a lost override, and the template check loses a track
// whose window no longer looks like the clicked patch although LK still follows it.
void test_track_loss_rule() {
  const fmt::Dims d = test::tiny_dims(fmt::kVariantDefault);
  Model m;
  DPGA_CHECK_EQ(model_init(&m, g_blob, blob_size, g_arena, fmt::arena_bytes(d)), kOk);
  Policy pol;
  DPGA_CHECK_EQ(policy_init(&pol, &m, g_tracker, sizeof g_tracker), kOk);
  const TrackLossRule def = policy_default_track_loss_rule();
  DPGA_CHECK(def.release == 0 && def.template_side == 11 && def.min_ncc_q15 == 0);
  DPGA_CHECK_EQ(pol.loss_rule.min_ncc_q15, 0);
  const TrackLossRule bad[] = {{2, 11, 0}, {-1, 11, 0}, {0, 4, 0}, {0, 1, 0}, {0, 17, 0}, {0, 11, -1}, {0, 11, 32769}};
  for (const TrackLossRule& r : bad) DPGA_CHECK_EQ(policy_set_track_loss_rule(&pol, r), kErrInvalidArgument);
  DPGA_CHECK_EQ(policy_set_track_loss_rule(nullptr, def), kErrNullPointer);
  DPGA_CHECK_EQ(policy_set_track_loss_rule(&pol, TrackLossRule{0, 15, 32768}), kOk);
  DPGA_CHECK_EQ(policy_set_track_loss_rule(&pol, TrackLossRule{1, 3, 0}), kOk);

  int32_t state[4] = {1 << 16, -(1 << 15), 3 << 14, 0};
  const uint8_t* frames[1] = {g_rgb};
  PolicyInput in{frames, state, 42};
  Outputs o;
  memset(&o, 0, sizeof o);
  PolicyOutput po = wire(&o);
  const KeypointOverride ov[2] = {{0, 0, {10 << 16, 12 << 16}}, {0, 1, {20 << 16, 8 << 16}}};
  TrackPoint tp[2];
  uint8_t ts[2];

  // Release: the flat frame loses the dynamic track and ends its override; the static one stays.
  DPGA_CHECK_EQ(policy_set_track_loss_rule(&pol, TrackLossRule{1, 11, 0}), kOk);
  DPGA_CHECK_EQ(policy_reset(&pol, ov, 2), kOk);
  DPGA_CHECK_EQ(policy_set_track_loss_rule(&pol, def), kOk);  // the next episode's, not this one's
  make_frame(0, 0, 1);
  DPGA_CHECK_EQ(policy_step(&pol, in, &po), kOk);
  make_frame(1, 0, 1);
  DPGA_CHECK_EQ(policy_track(&pol, frames, tp, ts), kOk);
  DPGA_CHECK_EQ(ts[0], kTrackOk);
  memset(g_rgb, 90, sizeof g_rgb);
  DPGA_CHECK_EQ(policy_track(&pol, frames, tp, ts), kOk);
  DPGA_CHECK(ts[0] != kTrackOk);
  DPGA_CHECK_EQ(pol.overridden[0][0], 0);
  DPGA_CHECK_EQ(tp[0].x, 0);
  DPGA_CHECK_EQ(tp[0].y, 0);
  DPGA_CHECK_EQ(tp[1].x, 20 << 16);
  DPGA_CHECK_EQ(pol.lost_count[0][0], 1);
  make_frame(2, 0, 1);
  DPGA_CHECK_EQ(policy_step(&pol, in, &po), kOk);  // encoded with the prediction for keypoint 0
  DPGA_CHECK_EQ(o.tracked[0].x, 0);
  DPGA_CHECK(o.status[0] != kTrackOk);  // the status of the loss stays until the next reset
  DPGA_CHECK_EQ(pol.lost_count[0][0], 1);
  DPGA_CHECK_EQ(pol.overridden[0][1], 1);
  // The next reset takes the default rule again: the same flat frame holds the override.
  DPGA_CHECK_EQ(policy_reset(&pol, ov, 2), kOk);
  make_frame(0, 0, 1);
  DPGA_CHECK_EQ(policy_track(&pol, frames, tp, ts), kOk);
  memset(g_rgb, 90, sizeof g_rgb);
  DPGA_CHECK_EQ(policy_track(&pol, frames, tp, ts), kOk);
  DPGA_CHECK(ts[0] != kTrackOk);
  DPGA_CHECK_EQ(pol.overridden[0][0], 1);
  DPGA_CHECK_EQ(tp[0].x, 10 << 16);

  // Template check (hold): a shifted frame passes it; the same shift with a flat 7x7 block over
  // the keypoint is still followed by LK (most of its 21 px window is unchanged) but fails the
  // check; the position is held.
  DPGA_CHECK_EQ(policy_set_track_loss_rule(&pol, TrackLossRule{0, 11, 29491}), kOk);
  DPGA_CHECK_EQ(policy_reset(&pol, ov, 1), kOk);
  make_frame(0, 0, 1);
  DPGA_CHECK_EQ(policy_track(&pol, frames, tp, ts), kOk);
  make_frame(1, 0, 1);
  DPGA_CHECK_EQ(policy_track(&pol, frames, tp, ts), kOk);
  DPGA_CHECK_EQ(ts[0], kTrackOk);
  const TrackPoint held = tp[0];
  make_frame(2, 0, 1);
  for (int32_t y = 9; y < 16; ++y)
    for (int32_t x = 9; x < 16; ++x) memset(g_rgb + 3 * (y * kW + x), 128, 3);
  int32_t err[2];
  {
    // LK alone (the policy's tracker config) follows this frame: the check is what loses it.
    alignas(4) static uint8_t mem[64 * 1024];
    Tracker t;
    const TrackerConfig tc = tracker_default_config(kW, kH);
    DPGA_CHECK(tracker_state_size(tc) <= sizeof mem);
    DPGA_CHECK_EQ(tracker_init(&t, tc, mem, sizeof mem), kOk);
    static uint8_t g0[kW * kH], g1[kW * kH];
    memcpy(g1, pol.gray[0], sizeof g1);  // frame 1's grey, kept by the policy
    DPGA_CHECK_EQ(tracker_set_reference(&t, g1, kW), kOk);
    rgb_to_gray(g_rgb, kW, kH, 3 * kW, g0, kW);
    TrackPoint nx;
    uint8_t st;
    DPGA_CHECK_EQ(tracker_track(&t, g0, kW, &held, &nx, &st, err, 1), kOk);
    DPGA_CHECK_EQ(st, kTrackOk);
  }
  DPGA_CHECK_EQ(policy_track(&pol, frames, tp, ts), kOk);
  DPGA_CHECK_EQ(ts[0], kTrackLostOcclusion);
  DPGA_CHECK_EQ(tp[0].x, held.x);
  DPGA_CHECK_EQ(tp[0].y, held.y);
  DPGA_CHECK_EQ(pol.lost_count[0][0], 1);
  DPGA_CHECK_EQ(pol.overridden[0][0], 1);
  // Held, it is tracked on from the blocked frame, whose window at the held position still shows
  // the block: the clean frames that follow keep failing the check, one lost frame each.
  for (int32_t f = 3; f < 6; ++f) {
    make_frame(f, 0, 1);
    DPGA_CHECK_EQ(policy_track(&pol, frames, tp, ts), kOk);
    DPGA_CHECK_EQ(ts[0], kTrackLostOcclusion);
    DPGA_CHECK_EQ(tp[0].x, held.x);
    DPGA_CHECK_EQ(pol.lost_count[0][0], f - 1);
  }
  h::print_u32(uint32_t(err[0]));
  h::print(" = LK mean |J - I| (Q8) on the blocked frame\n");
}

void test_coord_variant() {
  const fmt::Dims d = test::tiny_dims(fmt::kVariantCoord);
  const uint32_t n = test::build_random_blob(d, 11, g_copy, kBlobCapacity);
  Model m;
  DPGA_CHECK_EQ(model_init(&m, g_copy, n, g_arena, fmt::arena_bytes(d)), kOk);
  Policy pol;
  DPGA_CHECK_EQ(policy_init(&pol, &m, g_tracker, sizeof g_tracker), kOk);
  int32_t state[4] = {0, 1 << 16, -(1 << 16), 1 << 10};
  const uint8_t* frames[1] = {g_rgb};
  Outputs o;
  PolicyOutput po = wire(&o);
  make_frame(2, 1, 9);
  DPGA_CHECK_EQ(policy_step(&pol, PolicyInput{frames, state, 9}, &po), kOk);
  hash_outputs(o);
}

void test_conversions() {
  DPGA_CHECK_EQ(pixel_to_unit_q16(0, 128), -65536);
  DPGA_CHECK_EQ(pixel_to_unit_q16(127 << 16, 128), 65536);
  DPGA_CHECK_EQ(pixel_to_unit_q16(-1000 * 65536, 128), -65536);
  DPGA_CHECK_EQ(pixel_to_unit_q16(INT32_MAX, 128), 65536);
  DPGA_CHECK_EQ(unit_to_pixel_q16(-65536, 96), 0);
  DPGA_CHECK_EQ(unit_to_pixel_q16(65536, 96), 95 << 16);
  DPGA_CHECK_EQ(unit_to_pixel_q16(0, 97), 48 << 16);
}

constexpr uint32_t kModelHash = 0xd5fbc3d9u;  // x86-64: build/tm-host/tests/target/target_test_model --print

}  // namespace

int main(int argc, char** argv) {
  test_conversions();
  test_loader_statuses();
  test_policy();
  test_track_loss_rule();
  test_coord_variant();
  return harness::finish_with_hash(argc, argv, "model", harness::output_hash(), kModelHash, "model_hash");
}
