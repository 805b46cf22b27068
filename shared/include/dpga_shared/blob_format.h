// The .dpga model blob container: a fixed header, a section table and 16-byte aligned sections,
// protected by CRC32. This file fixes the container only; what each section holds (weights,
// quantization parameters, LUTs, DDIM coefficients, pseudoinverse) is defined by the model
// format (docs/model-format.md, with the quantizer). All fields little-endian.
//
//   offset  size  field
//   0       4     magic "DPGA" (bytes 44 50 47 41)
//   4       2     format version major (readers reject a different major)
//   6       2     format version minor (additions only: readers accept any minor)
//   8       4     CRC32 (IEEE) of bytes [12, total_size)
//   12      4     total_size: bytes of the whole blob
//   16      4     section_count (<= kBlobMaxSections)
//   20      4     section_table_offset (= kBlobHeaderSize)
//   24      8     reserved, 0
//   32      ...   section table: section_count entries of 16 bytes:
//                 tag (u32, e.g. a fourcc), offset (u32, multiple of 16), size (u32), flags (u32)
//   ...           section payloads, each inside [table end, total_size), not overlapping
#ifndef DPGA_SHARED_BLOB_FORMAT_H
#define DPGA_SHARED_BLOB_FORMAT_H

#include <stdint.h>

namespace dpga {
namespace blob {

constexpr uint32_t kMagic = 0x41475044u;  // "DPGA" little-endian
constexpr uint16_t kVersionMajor = 1;
constexpr uint16_t kVersionMinor = 0;
constexpr uint32_t kHeaderSize = 32;
constexpr uint32_t kSectionEntrySize = 16;
constexpr uint32_t kSectionAlignment = 16;
constexpr uint32_t kMaxSections = 256;

constexpr uint32_t kOffMagic = 0, kOffVersionMajor = 4, kOffVersionMinor = 6, kOffCrc = 8, kOffTotalSize = 12,
                   kOffSectionCount = 16, kOffSectionTable = 20;
constexpr uint32_t kCrcStart = 12;  // the CRC covers [kCrcStart, total_size)

// A four-character tag as the u32 the table stores ('W','G','T','S' -> "WGTS").
constexpr uint32_t tag(char a, char b, char c, char d) {
  return static_cast<uint32_t>(static_cast<uint8_t>(a)) | (static_cast<uint32_t>(static_cast<uint8_t>(b)) << 8) |
         (static_cast<uint32_t>(static_cast<uint8_t>(c)) << 16) | (static_cast<uint32_t>(static_cast<uint8_t>(d)) << 24);
}

}  // namespace blob
}  // namespace dpga

#endif
