#include "quant/quantized_model.h"

#include "util/error.h"

namespace dpga::quant {

void QuantizedModel::allocate(const fmt::Dims& d) {
  dims = d;
  sections.clear();
  fmt::for_each_section(d, [&](uint32_t id, uint32_t dtype, uint32_t count) {
    Section& s = sections[id];
    s.dtype = dtype;
    s.values.assign(count, 0);
  });
  const size_t ck = static_cast<size_t>(d.cameras) * d.keypoints;
  camera_names.resize(d.cameras);
  intrinsics_q16.resize(d.cameras, {0, 0, 0, 0});
  keypoint_names.resize(ck);
  keypoint_dynamic.resize(ck, 0);
}

const std::vector<int64_t>& QuantizedModel::at(uint32_t id) const {
  auto it = sections.find(id);
  require(it != sections.end(), "quantized model: no section " + section_name(id));
  return it->second.values;
}

std::vector<int64_t>& QuantizedModel::at(uint32_t id) {
  auto it = sections.find(id);
  require(it != sections.end(), "quantized model: no section " + section_name(id));
  return it->second.values;
}

std::string section_name(uint32_t id) {
  const uint32_t comp = id >> 16, layer = (id >> 4) & 0xFFF, role = id & 0xF;
  std::string c = comp == fmt::kUnet ? "unet" : comp == fmt::kGlobal ? "global" : "enc" + std::to_string(comp - 1);
  return c + ".L" + std::to_string(layer) + ".r" + std::to_string(role);
}

}  // namespace dpga::quant
