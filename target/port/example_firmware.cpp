// Example firmware: what a controller board runs each control period, on built-in data.
// Today: RGB camera frame -> gray -> tracker update of the two keypoints (one moving, one static
// in the DP-GA sense) -> the sampler's initial noise for a 16 x 7 action chunk from the caller's
// seed. It prints one hash of everything it produced; the hash must equal the host's.
// Then the policy step (tracker -> encoder -> override merge -> DDIM) on a model of the m7 sizes,
// two control periods with the first-frame clicks, folded into the same hash. Until the
// quantizer's trained m7 header is committed under models/, the model is a random-weight blob of
// the m7 layout built at start-up (tests/target/random_model.h); swap in the generated header
// (`alignas(16) const uint8_t NAME[]`, NAME_BYTES, NAME_ARENA_BYTES) to run the real policy.
#include <stdint.h>

#include "dpga/dpga.h"
#include "dpga_example_scene.h"
#include "dpga_port.h"
#include "dpga_shared/crc32.h"
#include "dpga_shared/gaussian.h"
#include "dpga_shared/little_endian.h"
#include "random_model.h"

namespace {

constexpr int32_t kWidth = 128, kHeight = 96;  // the m7 camera
constexpr int32_t kSteps = 4;
constexpr uint64_t kSeed = 2026;
// CRC32 of the run on x86-64 (build/tgt-host/target/port/dpga_example_firmware prints it).
constexpr uint32_t kExpectedHash = 0x1d880293u;

uint8_t g_rgb[kWidth * kHeight * 3];
uint8_t g_gray[kWidth * kHeight];
uint8_t g_tracker_state[48 * 1024];
alignas(16) uint8_t g_model_blob[2000 * 1024];
alignas(16) uint8_t g_arena[160 * 1024];
uint8_t g_policy_buffer[64 * 1024];

void print(const char* s) {
  size_t n = 0;
  while (s[n] != 0) ++n;
  dpga_port_write(s, n);
}
void print_hex(uint32_t v) {
  char buf[10] = {'0', 'x'};
  for (int i = 0; i < 8; ++i) buf[2 + i] = "0123456789abcdef"[(v >> (28 - 4 * i)) & 15u];
  dpga_port_write(buf, 10);
}

// Camera stand-in: the example scene as RGB (a colour tint per channel) moved by (ox, oy) Q8 px.
void capture_rgb(int32_t ox_q8, int32_t oy_q8) {
  for (int32_t y = 0; y < kHeight; ++y)
    for (int32_t x = 0; x < kWidth; ++x) {
      const int32_t v = dpga::example::scene_pixel(x * 256 - ox_q8, y * 256 - oy_q8);
      uint8_t* p = g_rgb + 3 * (y * kWidth + x);
      p[0] = static_cast<uint8_t>(v);
      p[1] = static_cast<uint8_t>((v * 3 + 40) / 4);
      p[2] = static_cast<uint8_t>(255 - v / 2);
    }
}

}  // namespace

int main() {
  uint32_t hash = 0;
  const dpga::TrackerConfig cfg = dpga::tracker_default_config(kWidth, kHeight);
  dpga::Tracker tracker;
  if (dpga::tracker_state_size(cfg) > sizeof g_tracker_state ||
      dpga::tracker_init(&tracker, cfg, g_tracker_state, sizeof g_tracker_state) != dpga::kOk) {
    print("firmware: tracker init failed\n");
    return 1;
  }
  capture_rgb(0, 0);
  dpga::rgb_to_gray(g_rgb, kWidth, kHeight, 3 * kWidth, g_gray, kWidth);
  dpga::tracker_set_reference(&tracker, g_gray, kWidth);
  dpga::TrackPoint keypoints[2] = {{50 << 16, 40 << 16}, {90 << 16, 60 << 16}};

  for (int32_t step = 1; step <= kSteps; ++step) {
    capture_rgb(160 * step, 90 * step);
    dpga::rgb_to_gray(g_rgb, kWidth, kHeight, 3 * kWidth, g_gray, kWidth);
    uint8_t status[2];
    int32_t error_q8[2];
    if (dpga::tracker_track(&tracker, g_gray, kWidth, keypoints, keypoints, status, error_q8, 2) != dpga::kOk) {
      print("firmware: tracker_track failed\n");
      return 1;
    }
    if (status[0] != dpga::kTrackOk || status[1] != dpga::kTrackOk) {
      print("firmware: a keypoint was lost\n");
      return 1;
    }
    int16_t noise[16 * 7];
    dpga::gaussian_fill_q12(noise, 16 * 7, kSeed, static_cast<uint32_t>(step));
    uint8_t bytes[2 * 9 + sizeof noise];
    for (int k = 0; k < 2; ++k) {
      dpga::le::write_i32(bytes + 9 * k, keypoints[k].x);
      dpga::le::write_i32(bytes + 9 * k + 4, keypoints[k].y);
      bytes[9 * k + 8] = status[k];
    }
    for (int i = 0; i < 16 * 7; ++i) dpga::le::write_i16(bytes + 18 + 2 * i, noise[i]);
    hash = dpga::crc32_update(hash, bytes, sizeof bytes);
  }
  // The policy: clicks on the first frame (keypoint 0 dynamic, keypoint 1 static).
  const dpga::fmt::Dims dims = dpga::test::m7_dims();
  const uint32_t blob_bytes = dpga::test::build_random_blob(dims, 2026, g_model_blob, sizeof g_model_blob);
  dpga::Model model;
  dpga::Policy policy;
  if (blob_bytes == 0 || dpga::model_init(&model, g_model_blob, blob_bytes, g_arena, sizeof g_arena) != dpga::kOk ||
      dpga::policy_init(&policy, &model, g_policy_buffer, sizeof g_policy_buffer) != dpga::kOk) {
    print("firmware: model / policy init failed\n");
    return 1;
  }
  const dpga::KeypointOverride clicks[2] = {{0, 0, {50 << 16, 40 << 16}}, {0, 1, {90 << 16, 60 << 16}}};
  dpga::policy_reset(&policy, clicks, 2);
  int32_t state[7] = {0, 1 << 14, -(1 << 14), 1 << 15, 0, -(1 << 15), 1 << 16};
  for (int32_t step = 0; step < 2; ++step) {
    capture_rgb(160 * step, 90 * step);
    const uint8_t* frames[1] = {g_rgb};
    int32_t actions[16 * 7], kp_px[4];
    uint8_t status[2];
    dpga::TrackPoint tracked[2];
    dpga::PolicyOutput out{};
    out.actions = actions;
    out.keypoints_px = kp_px;
    out.track_status = status;
    out.tracked_px = tracked;
    if (dpga::policy_step(&policy, dpga::PolicyInput{frames, state, kSeed + uint64_t(step)}, &out) != dpga::kOk) {
      print("firmware: policy_step failed\n");
      return 1;
    }
    hash = dpga::crc32_update(hash, actions, sizeof actions);
    hash = dpga::crc32_update(hash, kp_px, sizeof kp_px);
    hash = dpga::crc32_update(hash, tracked, sizeof tracked);
    hash = dpga::crc32_update(hash, status, sizeof status);
  }
  print("firmware hash ");
  print_hex(hash);
  if (hash != kExpectedHash) {
    print(" MISMATCH (want ");
    print_hex(kExpectedHash);
    print(")\n");
    return 1;
  }
  print(" ok\n");
  return 0;
}
