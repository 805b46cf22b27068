#pragma once
// QuantizedModel: the in-memory form of a .dpga blob (docs/model-format.md). The header fields
// plus one Section per entry of fmt::for_each_section(dims), each holding its elements widened
// to int64 (so the quantizer, the random generator and the integer reference share one
// container whatever the element type; the blob writer checks every value fits its dtype).
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "dpga_shared/model_format.h"

namespace dpga::quant {

struct Section {
  uint32_t dtype = 0;
  std::vector<int64_t> values;
};

struct QuantizedModel {
  fmt::Dims dims{};
  std::string task;
  std::vector<std::string> camera_names;               // [cameras]
  std::vector<std::array<int32_t, 4>> intrinsics_q16;  // [cameras] fx, fy, cx, cy
  std::vector<std::string> keypoint_names;             // [cameras * keypoints]
  std::vector<uint8_t> keypoint_dynamic;               // [cameras * keypoints]
  std::map<uint32_t, Section> sections;

  // Creates every section of `dims` with zero values (the layout of for_each_section).
  void allocate(const fmt::Dims& d);
  // Throws dpga::Error naming the id when a section is missing.
  const std::vector<int64_t>& at(uint32_t id) const;
  std::vector<int64_t>& at(uint32_t id);
  bool has(uint32_t id) const { return sections.count(id) != 0; }
};

// "enc0.L21.r3" style name of a section id, for error messages.
std::string section_name(uint32_t id);

}  // namespace dpga::quant
