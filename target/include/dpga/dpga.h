// dpga target library: the one public header.
//
// Dependency-free C++17 for controller boards: no heap, no exceptions, no RTTI, no floating
// point, no libc beyond <stdint.h>/<stddef.h> and memcpy/memset. Every call returns a Status;
// nothing aborts. All memory is caller-owned: a *_size() function tells how many bytes a buffer
// needs, the caller provides it (static array, linker section, ...), the library never allocates.
// Arithmetic is bit-exact across x86-64, aarch64, armhf and Cortex-M (docs/fixed-point.md).
//
// Contents: status codes; image helpers; the fixed-point pyramidal Lucas-Kanade tracker;
// reference integer kernels (dpga/kernels section below). The model loader, encoder, DDIM
// sampler and policy step are added here as they land (docs/target.md).
#ifndef DPGA_DPGA_H
#define DPGA_DPGA_H

#include <stddef.h>
#include <stdint.h>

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
  // Model blob statuses (loader): reserved range 16..31.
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
// next[i] is the new position (its last estimate if lost), status[i] a TrackStatus, and
// error_q8[i] (may be null) the mean |J - I| over the window at level 0 in grey levels * 256
// (0 if the point was lost before it was computed). Points may alias (prev == next).
Status tracker_track(Tracker* tracker, const uint8_t* gray, int32_t stride, const TrackPoint* prev,
                     TrackPoint* next, uint8_t* status, int32_t* error_q8, int32_t count);

}  // namespace dpga

#endif  // DPGA_DPGA_H
