// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, init and final xor 0xFFFFFFFF), the one
// zlib and PNG use: crc32("123456789") == 0xCBF43926. A 16-entry nibble table keeps it small.
#ifndef DPGA_SHARED_CRC32_H
#define DPGA_SHARED_CRC32_H

#include <stddef.h>
#include <stdint.h>

namespace dpga {

// Continue a CRC: start with crc = 0, feed chunks in order; the result is the final CRC.
inline uint32_t crc32_update(uint32_t crc, const void* data, size_t size) {
  static const uint32_t kNibble[16] = {
      0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu, 0x76DC4190u, 0x6B6B51F4u,
      0x4DB26158u, 0x5005713Cu, 0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu,
      0x9B64C2B0u, 0x86D3D2D4u, 0xA00AE278u, 0xBDBDF21Cu};
  const uint8_t* p = static_cast<const uint8_t*>(data);
  crc = ~crc;
  for (size_t i = 0; i < size; ++i) {
    crc ^= p[i];
    crc = (crc >> 4) ^ kNibble[crc & 15u];
    crc = (crc >> 4) ^ kNibble[crc & 15u];
  }
  return ~crc;
}

inline uint32_t crc32(const void* data, size_t size) { return crc32_update(0, data, size); }

}  // namespace dpga

#endif  // DPGA_SHARED_CRC32_H
