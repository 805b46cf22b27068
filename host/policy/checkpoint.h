#pragma once
// Training checkpoints: JSON metadata (config, variant, step, normalizers, data hash, RNG state)
// plus named tensors (weights, EMA weights, AdamW moments). Written atomically (temp + rename) and
// checksummed, so a killed training resumes from the last complete checkpoint and a damaged file
// is refused with one clear line.
//
// File layout (little-endian):
//   "DPGACKPT" | u32 version | u64 json_len | json bytes | u64 n_tensors |
//   n x ( u32 name_len | name | u32 ndim | ndim x u64 dims | prod(dims) x f32 ) | u64 fnv1a64(all before)
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace dpga::policy {

constexpr uint32_t kCheckpointVersion = 1;

struct NamedTensor {
  std::string name;
  std::vector<uint64_t> dims;
  std::vector<float> data;
};

struct Checkpoint {
  nlohmann::json meta;
  std::vector<NamedTensor> tensors;

  const NamedTensor* find(const std::string& name) const;
  // Returns the tensor or throws dpga::Error("checkpoint has no tensor 'name'").
  const NamedTensor& at(const std::string& name) const;
};

void save_checkpoint(const std::string& path, const Checkpoint& ckpt);  // atomic
Checkpoint load_checkpoint(const std::string& path);                    // validated

}  // namespace dpga::policy
