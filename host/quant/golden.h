#pragma once
// Golden vectors (tests/golden/README.md): named little-endian arrays holding the inputs and
// every intermediate of the integer reference for a model blob, so the target library can be
// checked bit for bit without the host.
//
// File: "DGOLDEN1" | u32 record count | records: u16 name length | name | u32 dtype (fmt::DType)
//       | u32 element count | elements (little-endian) | ... | u32 CRC-32 of everything before.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "quant/quantized_model.h"

namespace dpga::quant {

struct GoldenArray {
  uint32_t dtype = fmt::kI32;
  std::vector<int64_t> values;
};
using GoldenSet = std::map<std::string, GoldenArray>;

std::vector<uint8_t> serialize_golden(const GoldenSet& g);
GoldenSet parse_golden(const std::vector<uint8_t>& bytes);  // throws dpga::Error
GoldenSet read_golden_file(const std::string& path);

// The inputs of the golden episodes: a pool of frames with their states and keypoint labels,
// and per episode the call sequence (tests/golden/README.md "Episodes").
struct GoldenFrame {
  std::vector<uint8_t> rgb;       // [C][H][W][3]
  std::vector<int32_t> state_q16; // [Ds] raw (dataset units) Q16
  std::vector<int32_t> label_px;  // [C*K][2] Q16 pixels, the keypoints' positions (clicks start here)
};
enum GoldenCall : uint8_t { kCallTrack = 0, kCallObserve = 1, kCallStep = 2 };
struct GoldenEpisode {
  std::vector<int32_t> frame_ids;  // [N] into the pool
  std::vector<uint8_t> calls;      // [N] GoldenCall
  std::vector<int32_t> state_q16;  // [N][Ds] (the frame's state, or extremes)
  std::vector<int64_t> seeds;      // [N] DDIM noise seeds (bit patterns of uint64)
  std::vector<int32_t> clicks;     // [n][4] camera, keypoint, x_q16, y_q16 (policy_reset)
  std::vector<int32_t> track_loss_rule;  // [3] release, template side, min NCC Q15 set before the
                                         // reset (policy_set_track_loss_rule); empty = the default
};
struct GoldenInputs {
  std::vector<GoldenFrame> frames;
  std::vector<GoldenEpisode> episodes;
};

// The fixed plan of golden episodes over a frame pool of consecutive frames (at least 14): nine
// episodes of 8 calls (step, track, track, observe, step, track, observe, step). Episodes 0-6 on
// frames e..e+7: without overrides, with dynamic / static / all keypoints clicked near their
// labels, clicks outside the image, and extreme proprioception. Episodes 7-8 jump between
// distant frames (0, 1, 2, 13, 3, 12, ...) with every keypoint clicked and the template check at NCC
// 0.9, releasing (7) and holding (8) lost overrides. 27 policy steps in all.
GoldenInputs plan_golden_episodes(const fmt::Dims& d, std::vector<GoldenFrame> frames, uint64_t seed);
// A pool of synthetic frames (no dataset at hand): the quantizer's synthetic scenes, random
// states and labels.
std::vector<GoldenFrame> synthetic_golden_frames(const fmt::Dims& d, int count, uint64_t seed);

// Runs the host integer reference of the control loop (IntPolicy) over every episode and records
// the inputs and every output of every call.
GoldenSet make_golden(const QuantizedModel& m, const std::vector<uint8_t>& blob, const GoldenInputs& in);
// The inputs back out of a golden set (to regenerate it).
GoldenInputs golden_inputs(const GoldenSet& g);

}  // namespace dpga::quant
