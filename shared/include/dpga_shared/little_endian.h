// Little-endian readers/writers on byte pointers: the model blob and the golden vectors are
// little-endian whatever the machine, and unaligned reads never happen through casts.
#ifndef DPGA_SHARED_LITTLE_ENDIAN_H
#define DPGA_SHARED_LITTLE_ENDIAN_H

#include <stdint.h>

namespace dpga {
namespace le {

inline uint16_t read_u16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | (p[1] << 8));
}
inline uint32_t read_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}
inline uint64_t read_u64(const uint8_t* p) {
  return static_cast<uint64_t>(read_u32(p)) | (static_cast<uint64_t>(read_u32(p + 4)) << 32);
}
inline int16_t read_i16(const uint8_t* p) { return static_cast<int16_t>(read_u16(p)); }
inline int32_t read_i32(const uint8_t* p) { return static_cast<int32_t>(read_u32(p)); }
inline int64_t read_i64(const uint8_t* p) { return static_cast<int64_t>(read_u64(p)); }

inline void write_u16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline void write_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
inline void write_u64(uint8_t* p, uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
inline void write_i16(uint8_t* p, int16_t v) { write_u16(p, static_cast<uint16_t>(v)); }
inline void write_i32(uint8_t* p, int32_t v) { write_u32(p, static_cast<uint32_t>(v)); }

}  // namespace le
}  // namespace dpga

#endif  // DPGA_SHARED_LITTLE_ENDIAN_H
