// Speed figures on the board (or its emulator): ticks per tracker step (2 keypoints, 128 x 96,
// default config, pyramid build included), per RGB -> gray conversion, per conv2d_s8 call of an
// m7-like shape and conv1d_s16_s16 call of the int16 U-Net's deepest shape, per policy step of the shipped m7 (models/m7_ring.dpga) and its stages. On
// Cortex-M under `qemu-system-arm ... -icount shift=0` it first calibrates instructions per tick
// with a loop of known length, then prints instruction counts.
// Test: target_bench_firmware (cortex-m builds) fails if a tracker step exceeds its budget.
#include <stdint.h>

#include "dpga/dpga.h"
#include "dpga_example_scene.h"
#include "dpga_port.h"
#include "../src/model_internal.h"  // the policy step's stages, timed one by one below
#include "../src/kernels/wide.h"     // conv1d_s16_s16 (the int16 U-Net's conv)

#ifndef DPGA_BENCH_MODEL
#error "DPGA_BENCH_MODEL (path of the .dpga to time) must be defined by the build"
#endif
// The shipped model, 16-byte aligned in .rodata (flash on the board), as in example_firmware.cpp:
// trained weights and activation ranges decide which output-stage paths the kernels take, so the
// count is that of the model a board runs.
__asm__(".section .rodata\n.balign 16\n.global dpga_bench_model\ndpga_bench_model:\n.incbin \"" DPGA_BENCH_MODEL
        "\"\n.global dpga_bench_model_end\ndpga_bench_model_end:\n.byte 0\n.balign 4\n.previous\n");
extern "C" const uint8_t dpga_bench_model[], dpga_bench_model_end[];

namespace {

constexpr int32_t kWidth = 128, kHeight = 96;
uint8_t g_rgb[kWidth * kHeight * 3];
uint8_t g_gray[kWidth * kHeight];
uint8_t g_state[48 * 1024];
int8_t g_act_in[32 * 24 * 16];
int8_t g_act_out[32 * 24 * 32];
int8_t g_weights[32 * 3 * 3 * 16];
int32_t g_mult[128], g_shift[128];
int16_t g_s16_in[4 * 128], g_s16_out[4 * 128];
int8_t g_s16_weights[128 * 5 * 128];
int64_t g_s16_bias[128];
alignas(16) uint8_t g_arena[256 * 1024];
uint8_t g_policy_trackers[64 * 1024];

void print(const char* s) {
  size_t n = 0;
  while (s[n] != 0) ++n;
  dpga_port_write(s, n);
}
void print_u64(uint64_t v) {
  char buf[21];
  int n = 0;
  do { buf[20 - n++] = static_cast<char>('0' + v % 10u); v /= 10u; } while (v != 0);
  dpga_port_write(buf + 21 - n, static_cast<size_t>(n));
}

#if defined(DPGA_BENCH_PROFILE) && defined(__arm__) && !defined(__linux__)
// Profile build (-finstrument-functions -DDPGA_BENCH_PROFILE, see docs/target.md section 4):
// exclusive SysTick ticks per instrumented function during one policy step, attributed on a
// shadow call stack (the hooks' own cost lands in the caller). Addresses go through addr2line.
namespace profile {
constexpr int32_t kSlots = 512, kDepth = 64;
struct Slot { uintptr_t fn; uint64_t ticks; uint32_t calls; };
Slot g_slots[kSlots];
uintptr_t g_stack[kDepth];
int32_t g_depth = 0;
bool g_on = false;
uint32_t g_last = 0;
volatile uint32_t* const kSystCvr = reinterpret_cast<volatile uint32_t*>(0xE000E018u);

__attribute__((no_instrument_function)) Slot* slot_of(uintptr_t fn) {
  uint32_t h = (static_cast<uint32_t>(fn) >> 1) * 2654435761u;
  for (int32_t i = 0; i < kSlots; ++i) {
    Slot* s = &g_slots[(h + static_cast<uint32_t>(i)) % kSlots];
    if (s->fn == fn || s->fn == 0) { s->fn = fn; return s; }
  }
  return &g_slots[0];
}
// Ticks since the last event go to the function on top of the stack.
__attribute__((no_instrument_function)) void charge() {
  const uint32_t now = *kSystCvr & 0xFFFFFFu;  // counts down
  const uint32_t dt = (g_last - now) & 0xFFFFFFu;
  g_last = now;
  if (g_depth > 0) slot_of(g_stack[g_depth - 1])->ticks += dt;
}
__attribute__((no_instrument_function)) void start() {
  g_depth = 0;
  g_last = *kSystCvr & 0xFFFFFFu;
  g_on = true;
}
}  // namespace profile
}  // namespace

extern "C" __attribute__((no_instrument_function)) void __cyg_profile_func_enter(void* fn, void*) {
  if (!profile::g_on) return;
  profile::charge();
  if (profile::g_depth < profile::kDepth) profile::g_stack[profile::g_depth] = reinterpret_cast<uintptr_t>(fn);
  ++profile::g_depth;
  profile::slot_of(reinterpret_cast<uintptr_t>(fn))->calls += 1;
}
extern "C" __attribute__((no_instrument_function)) void __cyg_profile_func_exit(void*, void*) {
  if (!profile::g_on) return;
  profile::charge();
  if (profile::g_depth > 0) --profile::g_depth;
}

namespace {
namespace profile {
// One line per function: "prof <label> 0x<address> calls <n> instructions <count>"; clears the table.
void dump(const char* label, uint64_t milli_ipt) {
  g_on = false;
  for (int32_t i = 0; i < kSlots; ++i) {
    if (g_slots[i].fn == 0) continue;
    char hex[11] = "0x";
    for (int k = 0; k < 8; ++k) hex[2 + k] = "0123456789abcdef"[(g_slots[i].fn >> (28 - 4 * k)) & 15u];
    print("prof ");
    print(label);
    print(" ");
    dpga_port_write(hex, 10);
    print(" calls ");
    print_u64(g_slots[i].calls);
    print(" instructions ");
    print_u64(g_slots[i].ticks * milli_ipt / 1000u);
    print("\n");
    g_slots[i] = Slot{0, 0, 0};
  }
}
}  // namespace profile
#endif

#if defined(__arm__) && !defined(__linux__)
// 2 instructions per iteration (subs + bne), so 2 * n instructions in total.
__attribute__((noinline)) void known_loop(uint32_t n) {
  __asm__ volatile("1: subs %0, %0, #1\n bne 1b\n" : "+r"(n) : : "cc");
}
#endif

// Ticks -> instructions x 1000 per tick (Cortex-M under -icount shift=0), 0 elsewhere.
uint64_t calibrate_milli_instructions_per_tick() {
#if defined(__arm__) && !defined(__linux__)
  const uint32_t n = 2000000;
  const uint64_t t0 = dpga_port_ticks();
  known_loop(n);
  const uint64_t dt = dpga_port_ticks() - t0;
  return dt == 0 ? 0 : (uint64_t{2} * n * 1000u + dt / 2) / dt;
#else
  return 0;
#endif
}

void report(const char* what, uint64_t ticks, uint64_t milli_ipt) {
  print(what);
  print(": ");
  print_u64(ticks);
  print(" ticks");
  if (milli_ipt != 0) {
    print(", ~");
    print_u64((ticks * milli_ipt + 500u) / 1000u);
    print(" instructions");
  }
  print("\n");
}

}  // namespace

int main() {
  const uint64_t milli_ipt = calibrate_milli_instructions_per_tick();
  if (milli_ipt != 0) {
    print("calibration: ");
    print_u64(milli_ipt);
    print(" milli-instructions per tick\n");
  }
  for (int32_t y = 0; y < kHeight; ++y)
    for (int32_t x = 0; x < kWidth; ++x) {
      const uint8_t v = dpga::example::scene_pixel(x * 256, y * 256);
      g_rgb[3 * (y * kWidth + x)] = v;
      g_rgb[3 * (y * kWidth + x) + 1] = v;
      g_rgb[3 * (y * kWidth + x) + 2] = v;
    }
  uint64_t t0 = dpga_port_ticks();
  dpga::rgb_to_gray(g_rgb, kWidth, kHeight, 3 * kWidth, g_gray, kWidth);
  report("rgb_to_gray 128x96", dpga_port_ticks() - t0, milli_ipt);

  const dpga::TrackerConfig cfg = dpga::tracker_default_config(kWidth, kHeight);
  dpga::Tracker tracker;
  if (dpga::tracker_init(&tracker, cfg, g_state, sizeof g_state) != dpga::kOk) return 1;
  t0 = dpga_port_ticks();
  dpga::tracker_set_reference(&tracker, g_gray, kWidth);
  report("tracker_set_reference (pyramid)", dpga_port_ticks() - t0, milli_ipt);
  dpga::TrackPoint kp[2] = {{50 << 16, 40 << 16}, {90 << 16, 60 << 16}};
  uint64_t worst = 0, total = 0;
  for (int32_t step = 1; step <= 4; ++step) {
    dpga::example::render_frame(g_gray, kWidth, kHeight, 160 * step, 90 * step);
    uint8_t st[2];
    t0 = dpga_port_ticks();
    dpga::tracker_track(&tracker, g_gray, kWidth, kp, kp, st, nullptr, 2);
    const uint64_t dt = dpga_port_ticks() - t0;
    total += dt;
    worst = dt > worst ? dt : worst;
  }
  report("tracker_track, 2 keypoints (mean of 4)", total / 4, milli_ipt);
  report("tracker_track, 2 keypoints (worst)", worst, milli_ipt);

  // One m7-like backbone conv: 32x24x16 -> 32x24x32, 3x3 (3.5 M MACs).
  for (int32_t c = 0; c < 32; ++c) {
    g_mult[c] = 1 << 30;
    g_shift[c] = -8;
  }
  dpga::kernels::Conv2dDims d{24, 32, 16, 24, 32, 32, 3, 3, 1, 1, 1, 1};
  const dpga::kernels::Requant rq{g_mult, g_shift, 1, 0, -128, 127};
  t0 = dpga_port_ticks();
  dpga::kernels::conv2d_s8(g_act_in, 0, d, g_weights, nullptr, rq, g_act_out);
  report("conv2d_s8 32x24x16->32 3x3 (3538944 MACs)", dpga_port_ticks() - t0, milli_ipt);

  // The int16 U-Net's deepest conv: 4x128 -> 4x128, k 5, pad 2 (the int16 U-Net's
  // conv1d_s16_s16; 4 x 128 x 128 x 14 valid taps of 20 = 229376 MACs).
  uint32_t lcg = 1;
  for (int32_t i = 0; i < 4 * 128; ++i) g_s16_in[i] = static_cast<int16_t>((lcg = lcg * 1664525u + 1013904223u) >> 16);
  for (int32_t i = 0; i < 128 * 5 * 128; ++i) g_s16_weights[i] = static_cast<int8_t>((lcg = lcg * 1664525u + 1013904223u) >> 24);
  for (int32_t c = 0; c < 128; ++c) {
    g_mult[c] = 1 << 30;
    g_shift[c] = -12;
    g_s16_bias[c] = 0;
  }
  const dpga::kernels::Requant rq16{g_mult, g_shift, 1, 0, -32768, 32767};
  t0 = dpga_port_ticks();
  dpga::kernels::conv1d_s16_s16(g_s16_in, 4, 128, g_s16_weights, g_s16_bias, 4, 128, 5, 1, 2, rq16, g_s16_out);
  report("conv1d_s16_s16 4x128->128 k5 (229376 MACs)", dpga_port_ticks() - t0, milli_ipt);

  // One m7 policy step (encoder on the new frame + 8 DDIM steps over the U-Net) of the shipped model.
  const uint8_t* blob = dpga_bench_model;
  const size_t blob_bytes = size_t(dpga_bench_model_end - dpga_bench_model);
  dpga::Model model;
  dpga::Policy policy;
  if (dpga::model_arena_size(blob, blob_bytes) > sizeof g_arena ||
      dpga::model_init(&model, blob, blob_bytes, g_arena, sizeof g_arena) != dpga::kOk ||
      dpga::policy_tracker_buffer_size(&model) > sizeof g_policy_trackers ||
      dpga::policy_init(&policy, &model, g_policy_trackers, sizeof g_policy_trackers) != dpga::kOk ||
      model.dims.image_width != kWidth || model.dims.image_height != kHeight || model.dims.state_dim != 7) {
    print("FAIL: m7 model init\n");
    return 1;
  }
  print("m7 blob bytes ");
  print_u64(blob_bytes);
  print(", arena bytes ");
  print_u64(dpga::model_arena_size(blob, blob_bytes));
  print("\n");
  int32_t state[7] = {0, 1 << 14, -(1 << 14), 1 << 15, 0, -(1 << 15), 1 << 16};
  int32_t actions[16 * 7];
  const uint8_t* frames[1] = {g_rgb};
  dpga::PolicyOutput out{};
  out.actions = actions;
  for (int32_t step = 0; step < 2; ++step) {
#if defined(DPGA_BENCH_PROFILE) && defined(__arm__) && !defined(__linux__)
    if (step == 1) profile::start();
#endif
    t0 = dpga_port_ticks();
    dpga::policy_step(&policy, dpga::PolicyInput{frames, state, 7u + uint64_t(step)}, &out);
    report(step == 0 ? "policy_step m7 (first after reset)" : "policy_step m7", dpga_port_ticks() - t0, milli_ipt);
  }
#if defined(DPGA_BENCH_PROFILE) && defined(__arm__) && !defined(__linux__)
  profile::dump("policy_step", milli_ipt);
#endif

  // The step's stages on the state the last step left (the same work policy_step does for them):
  // the encoder on one frame, the FiLM accumulators, 8 DDIM steps over the U-Net.
  int8_t f[2 * 64];
  int32_t p[2 * 2];
#if defined(DPGA_BENCH_PROFILE) && defined(__arm__) && !defined(__linux__)
  profile::start();
#endif
  t0 = dpga_port_ticks();
  dpga::detail::encode_camera(model, 0, g_rgb, f, p);
  report("  stage: encoder (backbone + transformer + head)", dpga_port_ticks() - t0, milli_ipt);
#if defined(DPGA_BENCH_PROFILE) && defined(__arm__) && !defined(__linux__)
  profile::dump("encoder", milli_ipt);
#endif
  t0 = dpga_port_ticks();
  dpga::detail::film_accumulate(model);
  report("  stage: FiLM accumulators", dpga_port_ticks() - t0, milli_ipt);
#if defined(DPGA_BENCH_PROFILE) && defined(__arm__) && !defined(__linux__)
  profile::start();
#endif
  t0 = dpga_port_ticks();
  dpga::detail::ddim_sample(model, 8u, nullptr);
  report("  stage: 8 DDIM steps (U-Net)", dpga_port_ticks() - t0, milli_ipt);
#if defined(DPGA_BENCH_PROFILE) && defined(__arm__) && !defined(__linux__)
  profile::dump("unet", milli_ipt);
#endif

  // Budget check (instructions, only where they are measured): a tracker step <= 4 M.
  if (milli_ipt != 0 && worst * milli_ipt / 1000u > 4000000u) {
    print("FAIL: tracker step over its 4 M instruction budget\n");
    return 1;
  }
  print("bench done\n");
  return 0;
}
