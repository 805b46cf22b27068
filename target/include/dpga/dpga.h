// dpga target library: the one public header.
//
// Dependency-free C++17 for controller boards: no heap, no exceptions, no RTTI, no floating
// point, no libc beyond <stdint.h>/<stddef.h> and memcpy/memset. Every call returns a Status;
// nothing aborts. All memory is caller-owned: a *_size() function tells how many bytes a buffer
// needs, the caller provides it (static array, linker section, ...), the library never allocates.
// Arithmetic is bit-exact across x86-64, aarch64, armhf and Cortex-M (docs/fixed-point.md).
//
// Contents: status codes; image helpers; the fixed-point pyramidal Lucas-Kanade tracker;
// the model loader; the policy step (encoder, override merge, U-Net, DDIM); reference integer
// kernels (dpga/kernels section below). docs/target.md documents the API.
#ifndef DPGA_DPGA_H
#define DPGA_DPGA_H

#include <stddef.h>
#include <stdint.h>

#include "dpga_shared/model_format.h"

namespace dpga {

// ---------------------------------------------------------------------------------------------
// Status codes. 0 is success; every failure has its own value so callers (and tests) can tell
// them apart. Values are stable: they are part of the ABI and may be logged by firmware.
enum Status : int32_t {
  kOk = 0,
  kErrNullPointer = 1,        // a required pointer argument was null
  kErrInvalidArgument = 2,    // a size, count or parameter out of its documented range
  kErrBufferTooSmall = 3,     // caller buffer smaller than the matching *_size() result
  kErrNotInitialized = 4,     // object not initialised by its *_init() (or init failed)
  kErrNoReference = 5,        // tracker: no reference frame yet (call tracker_set_reference)
  kErrSizeMismatch = 6,       // input dimensions differ from those given at init
  kErrMisaligned = 7,         // a buffer that must be 16-byte aligned is not
  // Model blob statuses (the loader; checks and order in docs/model-format.md): 16..31.
  kErrBlobTruncated = 16,
  kErrBlobBadMagic = 17,
  kErrBlobBadVersion = 18,
  kErrBlobCrcMismatch = 19,
  kErrBlobMalformed = 20,
};

// A short constant name for a status ("ok", "null pointer", ...), for logs.
const char* status_name(Status status);

// ---------------------------------------------------------------------------------------------
// Images: 8-bit, row-major, `stride` bytes between rows (>= width * channels).

// BT.601 luma with OpenCV's fixed weights (identical to cv::cvtColor RGB2GRAY on 8-bit):
// gray = (9798 R + 19235 G + 3735 B + 16384) >> 15 (OpenCV 4's 15-bit weights, sum 2^15).
// rgb is interleaved R, G, B.
Status rgb_to_gray(const uint8_t* rgb, int32_t width, int32_t height, int32_t rgb_stride,
                   uint8_t* gray, int32_t gray_stride);

// One pyramid step, identical to cv::pyrDown on 8-bit images: 5x5 kernel [1 4 6 4 1]^2 / 256,
// rounded ((sum + 128) >> 8), BORDER_REFLECT_101, dst size ((w + 1) / 2, (h + 1) / 2).
// `row_scratch` holds src_width uint16 values.
Status pyr_down_u8(const uint8_t* src, int32_t src_width, int32_t src_height, int32_t src_stride,
                   uint8_t* dst, int32_t dst_stride, uint16_t* row_scratch);

// ---------------------------------------------------------------------------------------------
// Fixed-point pyramidal Lucas-Kanade tracker (Bouguet's formulation, as OpenCV's
// calcOpticalFlowPyrLK with flags = 0): integer Scharr gradients, Q14 bilinear weights, 2x2
// normal equations in 64-bit integers, minimum-eigenvalue and residual checks, lost status.
// Points are Q16.16 pixels, pixel centres at integer coordinates (OpenCV's convention).

constexpr int32_t kTrackerMaxLevels = 8;     // pyramid levels including level 0
constexpr int32_t kTrackerMaxWindow = 31;    // largest (odd) window side
constexpr int32_t kTrackerMaxDimension = 4096;

struct TrackPoint {
  int32_t x;  // Q16.16 pixels
  int32_t y;
};

enum TrackStatus : uint8_t {
  kTrackOk = 0,
  kTrackLostOutOfImage = 1,  // window left the image (at level 0), or the input point was outside
  kTrackLostLowTexture = 2,  // minimum eigenvalue of the gradient matrix below threshold
  kTrackLostHighError = 3,   // mean |J - I| over the window above max_error_q8
  kTrackLostOcclusion = 4,   // the policy's template check: NCC to the frame-0 patch too low
};

struct TrackerConfig {
  int32_t width;            // level-0 image size, 8..kTrackerMaxDimension
  int32_t height;
  int32_t max_level;        // as OpenCV's maxLevel (0 = no pyramid); reduced so every level is
                            // larger than the window, exactly like buildOpticalFlowPyramid
  int32_t window;           // window side, odd, 3..kTrackerMaxWindow (OpenCV winSize)
  int32_t max_iterations;   // per level, 1..100 (TermCriteria COUNT)
  int32_t epsilon_q16;      // stop when |delta| <= epsilon pixels, Q16 (TermCriteria EPS)
  int32_t min_eig_q20;      // OpenCV minEigThreshold * 2^20 (1e-4 -> 105)
  int32_t max_error_q8;     // lost if mean |J - I| (grey levels, Q8) exceeds it; 0 = no check
};

// Defaults = OpenCV's: window 21, maxLevel 3, 30 iterations, epsilon 0.01 px, minEig 1e-4,
// and a residual check at 48 grey levels.
TrackerConfig tracker_default_config(int32_t width, int32_t height);

// Pyramid levels actually used for a config (1..kTrackerMaxLevels), 0 if the config is invalid.
int32_t tracker_levels(const TrackerConfig& config);

// Bytes of caller memory the tracker needs for this config (two pyramids + window scratch);
// 0 if the config is invalid.
size_t tracker_state_size(const TrackerConfig& config);

// The tracker handle; its fields are private to the library (they point into the caller buffer).
struct Tracker {
  TrackerConfig config;
  int32_t levels;
  int32_t level_width[kTrackerMaxLevels];
  int32_t level_height[kTrackerMaxLevels];
  uint8_t* pyramid[2][kTrackerMaxLevels];
  uint8_t* scratch;
  int32_t reference;      // index (0/1) of the pyramid holding the reference frame
  int32_t has_reference;
  uint32_t magic;
};

// Validates the config and lays the tracker state out in `buffer` (any alignment; `size` bytes,
// at least tracker_state_size(config)). Nothing outside [buffer, buffer + size) is written.
Status tracker_init(Tracker* tracker, const TrackerConfig& config, void* buffer, size_t size);

// Makes `gray` (width x height, 8-bit) the reference frame (e.g. the first frame).
Status tracker_set_reference(Tracker* tracker, const uint8_t* gray, int32_t stride);

// Tracks `count` points from the reference frame to `gray`, then makes `gray` the reference.
// next[i] is the updated position (its last estimate if lost), status[i] a TrackStatus, and
// error_q8[i] (may be null) the mean |J - I| over the window at level 0 in grey levels * 256
// (0 if the point was lost before it was computed). Points may alias (prev == next).
Status tracker_track(Tracker* tracker, const uint8_t* gray, int32_t stride, const TrackPoint* prev,
                     TrackPoint* next, uint8_t* status, int32_t* error_q8, int32_t count);

// Template check (docs/fixed-point.md 6.1): the side x side patch of `gray` centred on the pixel
// nearest to `p` (border pixels repeated), row-major into `patch`, and the normalised
// cross-correlation of two such patches in Q15 (0 if either is flat). side odd, 3..kTrackTemplateMax.
constexpr int32_t kTrackTemplateMax = 15;
Status tracker_patch_u8(const uint8_t* gray, int32_t width, int32_t height, int32_t stride, TrackPoint p,
                        int32_t side, uint8_t* patch);
int32_t tracker_patch_ncc_q15(const uint8_t* a, const uint8_t* b, int32_t side);


// ---------------------------------------------------------------------------------------------
// Model: a const view of a validated .dpga blob (docs/model-format.md) plus the caller's arena
// (all mutable data of the policy). MuJoCo style: the blob is never written, the arena holds
// every activation, the cached encodings of the last obs_horizon frames and the conditioning.
// The blob and the arena must be 16-byte aligned (kErrMisaligned); the blob must outlive the
// Model. Multi-byte fields are read in place, so the target must be little-endian (all are).

struct Model {
  const uint8_t* blob;
  uint32_t blob_bytes;
  uint32_t section_count;
  fmt::Dims dims;
  uint8_t* arena;
  size_t arena_size;
  uint32_t magic;  // set by a successful model_init
};

// Arena bytes the model in `blob` needs (the header's arena_bytes), 0 if fewer than 28 bytes or
// the magic is wrong. Does not validate the blob: model_init does.
size_t model_arena_size(const uint8_t* blob, size_t size);

// Validates the blob with every check of docs/model-format.md section 1, in that order
// (kErrBlobTruncated, kErrBlobBadMagic, kErrBlobBadVersion, kErrBlobCrcMismatch,
// kErrBlobMalformed), then the arena (kErrBufferTooSmall if arena_size < arena_bytes, even by one
// byte). On failure the Model is marked uninitialised. Nothing outside the arena is written later.
Status model_init(Model* model, const uint8_t* blob, size_t size, uint8_t* arena, size_t arena_size);

// ---------------------------------------------------------------------------------------------
// Policy: tracker -> encoder -> override merge -> DDIM sampler (docs/target.md section 2).

// A first-frame correction ("click"): keypoint `keypoint` of camera `camera` is at `px` (Q16
// pixels). Clicks outside the image saturate to the border pixel.
struct KeypointOverride {
  int32_t camera;
  int32_t keypoint;
  TrackPoint px;
};

// What a lost track of an overridden dynamic keypoint does (docs/target.md, fixed-point.md 6.1).
struct TrackLossRule {
  int32_t release;        // 0: the override holds at its last position and is tracked on;
                          // 1: the override ends in that frame (the prediction path from then on)
  int32_t template_side;  // template check: patch side, odd, 3..kTrackTemplateMax
  int32_t min_ncc_q15;    // template check: kTrackLostOcclusion if the NCC to the frame-0 patch is
                          // below it, Q15 in 0..32768; 0 = no check
};

struct Policy {
  const Model* model;
  Tracker trackers[fmt::kMaxCameras];
  uint8_t* gray[fmt::kMaxCameras];
  uint8_t* templates[fmt::kMaxCameras];  // [keypoints][kTrackTemplateMax^2] frame-0 patches
  TrackLossRule loss_rule;               // set by policy_set_track_loss_rule
  TrackLossRule episode_rule;            // the rule policy_reset took for this episode
  int32_t overridden[fmt::kMaxCameras][fmt::kMaxKeypoints];  // 1 while the override holds
  TrackPoint override_px[fmt::kMaxCameras][fmt::kMaxKeypoints];
  uint8_t track_status[fmt::kMaxCameras][fmt::kMaxKeypoints];  // of the latest tracked frame
  int32_t lost_count[fmt::kMaxCameras][fmt::kMaxKeypoints];    // frames lost since the reset
  int32_t frames;          // frames encoded since the last reset
  int32_t tracked_frames;  // frames seen (tracked, observed or stepped) since the last reset
  uint32_t magic;
};

// Bytes of the caller buffer policy_init needs for the trackers, grey frames and templates (one
// per camera, tracker_default_config of the model's image size); 0 if the model is not initialised.
size_t policy_tracker_buffer_size(const Model* model);

// Binds a policy to an initialised model and lays the trackers out in `buffer` (any alignment).
// Leaves the policy reset without overrides, with the default track-loss rule.
Status policy_init(Policy* policy, const Model* model, void* buffer, size_t size);

// The default rule: hold the override, no template check ({0, 11, 0}).
TrackLossRule policy_default_track_loss_rule();
// Sets the rule the next policy_reset takes for its episode (the running episode keeps its own).
// kErrInvalidArgument: release not 0/1, side even or outside 3..kTrackTemplateMax, min_ncc_q15
// outside 0..32768.
Status policy_set_track_loss_rule(Policy* policy, const TrackLossRule& rule);

// Starts an episode: forgets the cached frames (the next encoded frame is duplicated over the
// whole obs horizon) and sets the first-frame keypoint overrides (count may be 0; camera /
// keypoint out of range -> kErrInvalidArgument). Dynamic overridden keypoints are tracked on every
// frame passed to policy_track / policy_observe / policy_step from then on; static ones stay
// where they were clicked. A lost track reports the TrackStatus; by the default rule it keeps the
// keypoint at its last tracked position (the override holds) and is tracked on from there on the
// next frame; with TrackLossRule::release the override ends (the prediction path is used).
// dp family: a `dp` model takes no overrides (count > 0 -> kErrInvalidArgument); for mop-box /
// mop-point the overrides are the prompt keypoints, drawn as markers (draw_markers_u8) on a copy
// of every frame the encoder sees, at their tracked positions.
Status policy_reset(Policy* policy, const KeypointOverride* overrides, int32_t count);
struct PolicyInput {
  const uint8_t* const* rgb;  // per camera, width x height interleaved RGB, tightly packed
  const int32_t* state;       // state_dim raw joint angles / gripper, Q16 dataset units
  uint64_t seed;              // initial DDIM noise (philox stream fmt::kNoiseStream)
};
// Outputs; every pointer except actions may be null.
struct PolicyOutput {
  int32_t* actions;         // [action_horizon][action_dim] Q16 dataset units (policy_step only);
                            // row 0 belongs to the oldest observation frame, so a controller
                            // executes rows obs_horizon - 1 ... (row obs_horizon - 1 = this frame)
  int16_t* sample;          // [action_horizon][action_dim] the final normalised sample, Q12
  int32_t* keypoints_unit;  // [cameras][keypoints][2] predicted, unit coordinates Q16 (not written: dp family)
  int32_t* keypoints_px;    // [cameras][keypoints][2] predicted, pixels Q16 (not written: dp family)
  int8_t* features;         // [cameras][keypoints][d_model] predicted features f (int8);
                            // dp family: [cameras][d_model], the global feature g
  TrackPoint* tracked_px;   // [cameras][keypoints] override positions in use (0 where none)
  uint8_t* track_status;    // [cameras][keypoints] TrackStatus of overridden dynamic keypoints
  int16_t* eps_trace;       // [ddim_steps][action_horizon][action_dim] U-Net eps per DDIM step
};
// The three calls of a control loop, one per camera frame (e.g. at 10 Hz with chunks of 16 of
// which 8 are executed: policy_step on frames 0, 8, 16, ..., policy_observe on the frame before
// each (the obs_horizon history) and policy_track on the others):
//   policy_track   — the tracker only (overridden dynamic keypoints follow the frame);
//   policy_observe — tracker + encoder: the frame enters the observation history, no sampling
//                    (output may be null; actions / sample / eps_trace are not written);
//   policy_step    — tracker + encoder + override merge + DDIM sampler -> the action chunk.
// Reproducible: the same model, reset, call sequence, frames, states and seeds give the same
// outputs bit for bit on every architecture.
Status policy_track(Policy* policy, const uint8_t* const* rgb, TrackPoint* tracked_px, uint8_t* track_status);
Status policy_observe(Policy* policy, const PolicyInput& input, PolicyOutput* output);
Status policy_step(Policy* policy, const PolicyInput& input, PolicyOutput* output);
// Unit <-> pixel conversions of model-format.md section 3.2 (size = image width or height).
int32_t pixel_to_unit_q16(int32_t px_q16, int32_t size);
int32_t unit_to_pixel_q16(int32_t unit_q16, int32_t size);

// MOP markers (mop-box / mop-point; docs/model-format.md 3.6), the pixels host/policy/markers.cpp
// draws on a uint8 HWC image: a square outline of half side box_half (thickness px, drawn inwards)
// around the rounded position, or the pixels whose centre is within dot_radius of it. Colour by
// keypoint index k: red, orange, blue, magenta, cyan, yellow, white, purple (k mod 8).
enum MarkerKind : int32_t { kMarkerBox = 0, kMarkerPoint = 1 };
struct MarkerStyle {
  int32_t box_half, thickness, dot_radius;
};
// The style for an image `width` pixels wide (128 -> box half 6, thickness 1, dot radius 3).
MarkerStyle marker_default_style(int32_t width);
// Draws marker k at px[k] (Q16 pixels) for every k < count with on[k] != 0 (on may be null = all),
// in order (later markers cover earlier ones), clipped to the image.
Status draw_markers_u8(uint8_t* rgb, int32_t width, int32_t height, const TrackPoint* px, const int32_t* on,
                       int32_t count, MarkerKind kind, const MarkerStyle& style);


// ---------------------------------------------------------------------------------------------
// Reference integer kernels (target/src/kernels/, one file per family). They take pointers,
// dims and scratch only; shapes and parameters are validated once by the caller (the model
// loader at init), so kernels do not check and return nothing. The exact arithmetic of each one
// is specified in docs/fixed-point.md ("Kernels") so an independent reference can be written.
// Layouts: activations channels-last (NHWC for 2-D, [length][channels] for 1-D), weights
// [out][kh][kw][in] / [out][k][in] / [out][in]; int8 activations are asymmetric (zero point),
// weights symmetric int8 per output channel with int32 bias at scale s_in * s_w.
namespace kernels {

// Per-output-channel requantization: out = clamp(zp + requantize(acc, multiplier[c], shift[c]),
// act_min, act_max). A per-tensor layer passes arrays of one value and channel_stride 0.
struct Requant {
  const int32_t* multiplier;
  const int32_t* shift;
  int32_t channel_stride;  // 1: per channel, 0: one (multiplier, shift) for all channels
  int32_t out_zero_point;
  int32_t act_min;         // fused activation clamp, within the output type's range
  int32_t act_max;
};

struct Conv2dDims {
  int32_t in_h, in_w, in_c;
  int32_t out_h, out_w, out_c;
  int32_t k_h, k_w;
  int32_t stride_h, stride_w;
  int32_t pad_top, pad_left;  // padding taps read the input zero point (real 0)
};

// 2-D convolution, int8 NHWC input, weights [out_c][k_h][k_w][in_c], bias int32 (may be null).
void conv2d_s8(const int8_t* in, int32_t in_zero_point, const Conv2dDims& d, const int8_t* weights,
               const int32_t* bias, const Requant& rq, int8_t* out);

// 1-D convolution, input [in_len][in_c], weights [out_c][k][in_c]; out_len given by the caller
// (= (in_len + 2 pad - k) / stride + 1 for symmetric padding).
void conv1d_s8(const int8_t* in, int32_t in_zero_point, int32_t in_len, int32_t in_c, const int8_t* weights,
               const int32_t* bias, int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad,
               const Requant& rq, int8_t* out);

// Transposed 1-D convolution (PyTorch ConvTranspose1d semantics): input i, tap j contribute to
// output t = i * stride + j - pad. Weights [out_c][k][in_c]. scratch: out_len * out_c int32.
void conv_transpose1d_s8(const int8_t* in, int32_t in_zero_point, int32_t in_len, int32_t in_c,
                         const int8_t* weights, const int32_t* bias, int32_t out_len, int32_t out_c, int32_t k,
                         int32_t stride, int32_t pad, const Requant& rq, int32_t* scratch, int8_t* out);

// The same 1-D convolution with an int16 output (e.g. the U-Net's last conv emitting eps):
// clamp to [act_min, act_max] within the int16 range.
void conv1d_s8_s16(const int8_t* in, int32_t in_zero_point, int32_t in_len, int32_t in_c, const int8_t* weights,
                   const int32_t* bias, int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad,
                   const Requant& rq, int16_t* out);

// 1-D convolution of int16 activations (symmetric, zero point 0, e.g. the DDIM sample x_t)
// with int8 weights: int64 accumulators and bias, output stage requantize64 (fixed-point.md).
void conv1d_s16_s8(const int16_t* in, int32_t in_len, int32_t in_c, const int8_t* weights, const int64_t* bias,
                   int32_t out_len, int32_t out_c, int32_t k, int32_t stride, int32_t pad, const Requant& rq,
                   int8_t* out);

// Fully connected: out[b][o] = rq(bias[o] + sum_i (in[b][i] - zp) * w[o][i]).
void linear_s8(const int8_t* in, int32_t in_zero_point, int32_t batch, int32_t in_features, const int8_t* weights,
               const int32_t* bias, int32_t out_features, const Requant& rq, int8_t* out);

// Activation x activation: out[m][n] = rq(sum_k (a[m][k] - zp_a) * (b[n][k] - zp_b)), i.e.
// A (m x k) times B^T with B given as n x k (attention scores Q K^T; for A V pass V^T).
void matmul_s8(const int8_t* a, int32_t a_zero_point, const int8_t* b, int32_t b_zero_point, int32_t m, int32_t n,
               int32_t k, const Requant& rq, int8_t* out);

// Elementwise add with rescaling (TFLite ADD): x_i' = requantize((x_i - zp_i) << left_shift,
// m_i, s_i); out = clamp(zp_out + requantize(x_1' + x_2', m_out, s_out), act_min, act_max).
struct AddParams {
  int32_t zero_point1, multiplier1, shift1;
  int32_t zero_point2, multiplier2, shift2;
  int32_t left_shift;  // headroom, 20 for int8 as in TFLite
  int32_t out_multiplier, out_shift, out_zero_point, act_min, act_max;
};
void add_s8(const int8_t* in1, const int8_t* in2, int32_t count, const AddParams& p, int8_t* out);

// Elementwise multiply (TFLite MUL): out = clamp(zp_out + requantize((x1 - zp1) (x2 - zp2), m, s)).
// `in2` is broadcast along rows when in2_stride == 0 for a [rows][cols] in1 (FiLM scale).
void mul_s8(const int8_t* in1, int32_t zero_point1, const int8_t* in2, int32_t zero_point2, int32_t rows,
            int32_t cols, int32_t in2_row_stride, int32_t multiplier, int32_t shift, int32_t out_zero_point,
            int32_t act_min, int32_t act_max, int8_t* out);

// ReLU (or any clamp) in the input's quantization: out = clamp(x, max(zp, act_min), act_max).
void relu_s8(const int8_t* in, int32_t count, int32_t zero_point, int32_t act_max, int8_t* out);

// Max pooling NHWC, window k_h x k_w, stride, padding taps ignored (max over valid taps).
void maxpool2d_s8(const int8_t* in, int32_t in_h, int32_t in_w, int32_t c, int32_t k_h, int32_t k_w,
                  int32_t stride_h, int32_t stride_w, int32_t pad_top, int32_t pad_left, int32_t out_h,
                  int32_t out_w, int8_t* out);

// Table activations generated on the host (Mish, GELU, ...): int8 -> int8 with 256 entries
// (out = table[x + 128]); int16 -> int16 with 513 entries and linear interpolation:
// u = x + 32768, i = u >> 7, f = u & 127, out = t[i] + round_half_away((t[i+1] - t[i]) * f / 128).
void lut_s8(const int8_t* in, int32_t count, const int8_t* table256, int8_t* out);
void lut_s16(const int16_t* in, int32_t count, const int16_t* table513, int16_t* out);

// Softmax over each row of int8 scores: d = row_max - x (0..255), e = exp_table[d] (uint16,
// exp(-d * s_in * beta) in Q15, table[0] = 32768 allowed as 0x8000), s = sum e,
// out = min(32767, (e * floor((2^30 + s / 2) / s) + 2^14) >> 15): probabilities in Q15 int16.
void softmax_s8_s16(const int8_t* in, int32_t rows, int32_t cols, const uint16_t* exp_table256, int16_t* out);

// Group normalisation over [len][channels] (GroupNorm: groups of channels x all positions;
// LayerNorm: groups = 1 per row, call with len = 1 for each row), then a per-channel affine and
// requantization: z = (x - mean) / sqrt(var + eps) in Q11, out = rq(z * gamma[c] + beta[c]).
// epsilon_n2 = eps / s_in^2 * n^2 with n = len * channels / groups (computed by the quantizer).
// Exact integer recipe in docs/fixed-point.md.
struct NormParams {
  int32_t in_zero_point;
  int32_t groups;
  int64_t epsilon_n2;
  const int16_t* gamma;  // per channel
  const int32_t* beta;   // per channel, at the scale of z * gamma
};
void group_norm_s8(const int8_t* in, int32_t len, int32_t channels, const NormParams& p, const Requant& rq,
                   int8_t* out);
void group_norm_s8_s16(const int8_t* in, int32_t len, int32_t channels, const NormParams& p, const Requant& rq,
                       int16_t* out);

// ----- Operations of the DP-GA graph defined in docs/quantization.md section 2 ("Operations
// beyond docs/fixed-point.md"); implemented exactly as written there.

// Attention output: O[m][h D + n] = sat8(sat32(requantize(sum_k P[m][k] (V[k][h D + n] - zp_v),
// mult, shift) + out_zp)), P int16 Q15 [lq][lk], V int8 [lk][e]; only columns [h D, h D + D)
// of O ([lq][e]) are written. Requires lk <= 256.
void pv_s16_s8(const int16_t* p, const int8_t* v, int32_t v_zero_point, int32_t lq, int32_t lk, int32_t e,
               int32_t head, int32_t head_dim, int32_t multiplier, int32_t shift, int32_t out_zero_point, int8_t* out);

// FiLM: y[t][c] = sat8(sat32(requantize(sat32(Sc[c] (h[t][c] - h_zp) + Bc[c]), mult, shift) + out_zp)),
// products in int64. h, y: [len][channels].
void film_s8(const int8_t* h, int32_t h_zero_point, int32_t len, int32_t channels, const int16_t* scale,
             const int32_t* bias, int32_t multiplier, int32_t shift, int32_t out_zero_point, int8_t* out);

// Requantizing concatenation along channels: out [len][ca + cb] from a [len][ca], b [len][cb]:
// out = sat8(sat32(requantize(x - zp_x, m_x, s_x) + zp_out)).
void concat_s8(const int8_t* a, int32_t zp_a, int32_t m_a, int32_t s_a, int32_t ca, const int8_t* b, int32_t zp_b,
               int32_t m_b, int32_t s_b, int32_t cb, int32_t len, int32_t out_zero_point, int8_t* out);

// Keypoint head: p[j] = requantize(bias[j] + sum_e (f[e] - in_zp) w[j][e], M[j], S[j]) (int32,
// no zero point, no clamp). w [outputs][e].
void head_q16(const int8_t* f, int32_t in_zero_point, int32_t e, const int8_t* weights, const int32_t* bias,
              const int32_t* multiplier, const int32_t* shift, int32_t outputs, int32_t* out);

// Override merge: z[i] = sat8(sat32(rdbp64(sum_j Ap[i][j] (int64(p[j]) - b[j]), 30)) + zp_f),
// Ap int32 [e][j_count]; the int64 sum saturates (reachable only with out-of-range inputs).
void override_s8(const int32_t* p, const int32_t* pinv, const int32_t* b, int32_t j_count, int32_t e,
                 int32_t zero_point, int8_t* out);

// q[i] = sat8(sat32(requantize(v[i], M, s) + zp)) (state / coordinates into int8).
void convert_q16_s8(const int32_t* v, int32_t count, int32_t multiplier, int32_t shift, int32_t zero_point,
                    int8_t* out);

// n[i] = sat32(rdbp64((int64(s[i]) - mid[i]) * inv_half[i], 16)) (normalise to [-1, 1] in Q16).
void normalize_q16(const int32_t* s, const int32_t* mid, const int32_t* inv_half, int32_t count, int32_t* out);

// One DDIM step (clip) on the Q12 sample, in place allowed (x == out):
// x0 = clamp(rdbp64(A x - B eps, 32), -4096, 4096), out = sat16(rdbp64(C x0 + D eps + S z, 32)),
// z the step's Q12 Gaussian noise (null when S = 0, i.e. eta = 0), coefficients int64 Q32 with
// |c| < 2^46 (model-format.md section 3.5).
void ddim_step_s16(const int16_t* x, const int16_t* eps, const int16_t* z, int32_t count, int64_t a, int64_t b,
                   int64_t c, int64_t d, int64_t s, int16_t* out);

// Actions from the final sample: a[t][i] = sat32(amid[i] + rdbp64(x[t][i] * ahalf[i], 12)), Q16.
void actions_q16(const int16_t* x, int32_t steps, int32_t dims, const int32_t* amid, const int32_t* ahalf,
                 int32_t* out);

}  // namespace kernels

}  // namespace dpga

#endif  // DPGA_DPGA_H
