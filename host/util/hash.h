#pragma once
// 64-bit FNV-1a: the host's content hash (data hashes in checkpoints, checkpoint checksums).
#include <cstddef>
#include <cstdint>

namespace dpga {

constexpr uint64_t kFnv64Offset = 14695981039346656037ull;

inline uint64_t fnv1a64(uint64_t h, const void* data, size_t n) {
  const auto* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

}  // namespace dpga
