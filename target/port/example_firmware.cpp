// Example firmware: what a controller board runs each control period, on built-in data.
// First the tracker alone: RGB camera frame -> gray -> tracker update of two keypoints -> the
// sampler's initial noise for a 16 x 7 action chunk from the caller's seed. Then the control loop
// of the bundled model (models/m7_ring.dpga, linked into flash by .incbin; the quantizer's C
// header, `dpga quantize --header`, does the same for a board's own build): first-frame clicks,
// then per camera frame at 10 Hz policy_step (frames 0, 8), policy_observe (the frame before a
// step) or policy_track (the others). It prints the first action chunk's first row and one hash
// of everything it produced; the hash must equal the host's on every architecture.
#include <stdint.h>

#include "dpga/dpga.h"
#include "dpga_example_scene.h"
#include "dpga_port.h"
#include "dpga_shared/crc32.h"
#include "dpga_shared/gaussian.h"
#include "dpga_shared/little_endian.h"

#ifndef DPGA_FIRMWARE_MODEL
#error "DPGA_FIRMWARE_MODEL (path of the bundled .dpga) must be defined by the build"
#endif
// The bundled model, 16-byte aligned in .rodata (flash on the board).
__asm__(".section .rodata\n.balign 16\n.global dpga_bundled_model\ndpga_bundled_model:\n.incbin \"" DPGA_FIRMWARE_MODEL
        "\"\n.global dpga_bundled_model_end\ndpga_bundled_model_end:\n.byte 0\n.balign 4\n.previous\n");
extern "C" const uint8_t dpga_bundled_model[], dpga_bundled_model_end[];

namespace {

constexpr int32_t kWidth = 128, kHeight = 96;  // the m7 camera
constexpr int32_t kSteps = 4;
constexpr uint64_t kSeed = 2026;
// CRC32 of the run on x86-64 (build/tgt-host/target/port/dpga_example_firmware prints it).
constexpr uint32_t kExpectedHash = 0x14f4dbf7u;

uint8_t g_rgb[kWidth * kHeight * 3];
uint8_t g_gray[kWidth * kHeight];
uint8_t g_tracker_state[48 * 1024];
alignas(16) uint8_t g_arena[256 * 1024];
uint8_t g_policy_buffer[64 * 1024];

void print(const char* s) {
  size_t n = 0;
  while (s[n] != 0) ++n;
  dpga_port_write(s, n);
}
void print_int(int32_t v) {
  char buf[12];
  int n = 0;
  uint32_t u = v < 0 ? 0u - uint32_t(v) : uint32_t(v);
  do { buf[11 - n++] = char('0' + u % 10u); u /= 10u; } while (u != 0);
  if (v < 0) buf[11 - n++] = '-';
  dpga_port_write(buf + 12 - n, size_t(n));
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
  // The control loop of the bundled model: clicks on the first frame (keypoint 0 is the task's
  // dynamic keypoint, keypoint 1 its static one), then 10 frames at 10 Hz.
  const uint8_t* blob = dpga_bundled_model;
  const size_t blob_bytes = size_t(dpga_bundled_model_end - dpga_bundled_model);
  dpga::Model model;
  dpga::Policy policy;
  if (dpga::model_arena_size(blob, blob_bytes) > sizeof g_arena ||
      dpga::model_init(&model, blob, blob_bytes, g_arena, sizeof g_arena) != dpga::kOk ||
      dpga::policy_tracker_buffer_size(&model) > sizeof g_policy_buffer ||
      dpga::policy_init(&policy, &model, g_policy_buffer, sizeof g_policy_buffer) != dpga::kOk ||
      model.dims.image_width != kWidth || model.dims.image_height != kHeight || model.dims.state_dim != 7) {
    print("firmware: model / policy init failed\n");
    return 1;
  }
  const dpga::KeypointOverride clicks[2] = {{0, 0, {50 << 16, 40 << 16}}, {0, 1, {90 << 16, 60 << 16}}};
  dpga::policy_reset(&policy, clicks, 2);
  int32_t state[7] = {0, -(1 << 16), 1 << 16, -(1 << 15), -(1 << 16), 0, 1 << 16};  // joints [rad] Q16, gripper
  const int32_t Ta = model.dims.action_horizon, Da = model.dims.action_dim;
  for (int32_t frame = 0; frame < 10; ++frame) {
    capture_rgb(160 * frame, 90 * frame);
    const uint8_t* frames[1] = {g_rgb};
    int32_t actions[64 * 16], kp_px[2 * 2 * 4];
    uint8_t status[4];
    dpga::TrackPoint tracked[4];
    dpga::PolicyOutput out{};
    out.actions = actions;
    out.keypoints_px = kp_px;
    out.track_status = status;
    out.tracked_px = tracked;
    const dpga::PolicyInput in{frames, state, kSeed + uint64_t(frame)};
    const int32_t phase = frame % model.dims.action_execute;
    dpga::Status s;
    if (phase == 0) s = dpga::policy_step(&policy, in, &out);
    else if (phase == model.dims.action_execute - 1) s = dpga::policy_observe(&policy, in, &out);
    else s = dpga::policy_track(&policy, frames, tracked, status);
    if (s != dpga::kOk) {
      print("firmware: policy call failed: ");
      print(dpga::status_name(s));
      print("\n");
      return 1;
    }
    hash = dpga::crc32_update(hash, tracked, sizeof(dpga::TrackPoint) * 2);
    hash = dpga::crc32_update(hash, status, 2);
    if (phase == 0) {
      hash = dpga::crc32_update(hash, actions, sizeof(int32_t) * size_t(Ta * Da));
      hash = dpga::crc32_update(hash, kp_px, sizeof(int32_t) * 4);
      print("frame ");
      print_int(frame);
      print(": action[0] (Q16) =");
      for (int32_t j = 0; j < Da; ++j) {
        print(" ");
        print_int(actions[j]);
      }
      print("\n");
    }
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
