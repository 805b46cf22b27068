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

struct GoldenOptions {
  int cases = 20;
  int frames = 6;        // distinct synthetic frames shared by the cases
  uint64_t seed = 2026;  // frames, states, overrides and noise seeds
};

// Runs the integer reference on `cases` inputs (frame pairs from a pool, raw states, noise
// seeds, overrides of a subset of keypoints on every other case) and records everything.
GoldenSet make_golden(const QuantizedModel& m, const std::vector<uint8_t>& blob, const GoldenOptions& opt);

}  // namespace dpga::quant
