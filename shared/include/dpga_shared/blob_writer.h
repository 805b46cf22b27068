// Host-only writer of the .dpga container (blob_format.h): sections in, one byte vector out, with
// offsets aligned, the table filled and the CRC computed. The quantizer/exporter builds models
// with it; tests build valid and corrupted blobs with it.
#ifndef DPGA_SHARED_BLOB_WRITER_H
#define DPGA_SHARED_BLOB_WRITER_H

#if defined(DPGA_TARGET)
#error "blob_writer.h is host-only (std::vector); the target reads blobs with dpga::blob_open"
#endif

#include <cstdint>
#include <stdexcept>
#include <vector>

#include "dpga_shared/blob_format.h"
#include "dpga_shared/crc32.h"
#include "dpga_shared/little_endian.h"

namespace dpga {
namespace blob {

struct SectionData {
  uint32_t tag;
  uint32_t flags;
  std::vector<uint8_t> bytes;
};

inline std::vector<uint8_t> write_blob(const std::vector<SectionData>& sections,
                                       uint16_t version_major = kVersionMajor,
                                       uint16_t version_minor = kVersionMinor) {
  if (sections.size() > kMaxSections) throw std::invalid_argument("write_blob: too many sections");
  auto align = [](uint64_t v) { return (v + kSectionAlignment - 1) / kSectionAlignment * kSectionAlignment; };
  uint64_t offset = align(kHeaderSize + kSectionEntrySize * sections.size());
  std::vector<uint32_t> offsets;
  for (const SectionData& s : sections) {
    offsets.push_back(static_cast<uint32_t>(offset));
    offset = align(offset + s.bytes.size());
  }
  if (offset > 0xFFFFFFFFull) throw std::invalid_argument("write_blob: blob larger than 4 GiB");
  std::vector<uint8_t> out(static_cast<size_t>(offset), 0);
  le::write_u32(out.data() + kOffMagic, kMagic);
  le::write_u16(out.data() + kOffVersionMajor, version_major);
  le::write_u16(out.data() + kOffVersionMinor, version_minor);
  le::write_u32(out.data() + kOffTotalSize, static_cast<uint32_t>(out.size()));
  le::write_u32(out.data() + kOffSectionCount, static_cast<uint32_t>(sections.size()));
  le::write_u32(out.data() + kOffSectionTable, kHeaderSize);
  for (size_t i = 0; i < sections.size(); ++i) {
    uint8_t* e = out.data() + kHeaderSize + kSectionEntrySize * i;
    le::write_u32(e, sections[i].tag);
    le::write_u32(e + 4, offsets[i]);
    le::write_u32(e + 8, static_cast<uint32_t>(sections[i].bytes.size()));
    le::write_u32(e + 12, sections[i].flags);
    for (size_t b = 0; b < sections[i].bytes.size(); ++b) out[offsets[i] + b] = sections[i].bytes[b];
  }
  le::write_u32(out.data() + kOffCrc, crc32(out.data() + kCrcStart, out.size() - kCrcStart));
  return out;
}

// Recomputes the CRC field (tests use it to reach the structural checks with corrupted tables).
inline void reseal_blob(std::vector<uint8_t>* blob) {
  if (blob->size() < kHeaderSize) return;
  const uint32_t total = le::read_u32(blob->data() + kOffTotalSize);
  const size_t end = total < blob->size() ? total : blob->size();
  if (end < kCrcStart) return;
  le::write_u32(blob->data() + kOffCrc, crc32(blob->data() + kCrcStart, end - kCrcStart));
}

}  // namespace blob
}  // namespace dpga

#endif
