// The .dpga container reader: every check happens here, once, with 64-bit arithmetic so no
// field value can overflow an offset computation; afterwards sections are plain pointers.
#include "dpga/dpga.h"
#include "dpga_shared/blob_format.h"
#include "dpga_shared/crc32.h"
#include "dpga_shared/little_endian.h"

namespace dpga {

Status blob_open(const void* data, size_t size, BlobView* view) {
  if (data == nullptr || view == nullptr) return kErrNullPointer;
  const uint8_t* p = static_cast<const uint8_t*>(data);
  if ((reinterpret_cast<uintptr_t>(p) & (blob::kSectionAlignment - 1)) != 0) return kErrMisaligned;
  if (size < blob::kHeaderSize) return kErrBlobTruncated;
  if (le::read_u32(p + blob::kOffMagic) != blob::kMagic) return kErrBlobBadMagic;
  if (le::read_u16(p + blob::kOffVersionMajor) != blob::kVersionMajor) return kErrBlobBadVersion;
  const uint32_t total = le::read_u32(p + blob::kOffTotalSize);
  if (total < blob::kHeaderSize) return kErrBlobMalformed;
  if (total > size) return kErrBlobTruncated;
  if (crc32(p + blob::kCrcStart, total - blob::kCrcStart) != le::read_u32(p + blob::kOffCrc)) return kErrBlobCrcMismatch;

  for (uint32_t i = 24; i < blob::kHeaderSize; ++i)
    if (p[i] != 0) return kErrBlobMalformed;
  const uint32_t count = le::read_u32(p + blob::kOffSectionCount);
  if (count > blob::kMaxSections || le::read_u32(p + blob::kOffSectionTable) != blob::kHeaderSize)
    return kErrBlobMalformed;
  const uint64_t table_end = uint64_t{blob::kHeaderSize} + uint64_t{blob::kSectionEntrySize} * count;
  if (table_end > total) return kErrBlobMalformed;
  uint64_t previous_end = table_end;
  for (uint32_t i = 0; i < count; ++i) {
    const uint8_t* e = p + blob::kHeaderSize + blob::kSectionEntrySize * i;
    const uint64_t offset = le::read_u32(e + 4), bytes = le::read_u32(e + 8);
    if ((offset & (blob::kSectionAlignment - 1)) != 0 || offset < previous_end || offset + bytes > total)
      return kErrBlobMalformed;
    previous_end = offset + bytes;
    const uint32_t t = le::read_u32(e);
    for (uint32_t j = 0; j < i; ++j)
      if (le::read_u32(p + blob::kHeaderSize + blob::kSectionEntrySize * j) == t) return kErrBlobMalformed;
  }
  view->base = p;
  view->total_size = total;
  view->section_count = count;
  view->version_major = le::read_u16(p + blob::kOffVersionMajor);
  view->version_minor = le::read_u16(p + blob::kOffVersionMinor);
  return kOk;
}

Status blob_section(const BlobView& view, uint32_t tag, BlobSection* section) {
  if (view.base == nullptr || section == nullptr) return kErrNullPointer;
  for (uint32_t i = 0; i < view.section_count; ++i) {
    const uint8_t* e = view.base + blob::kHeaderSize + blob::kSectionEntrySize * i;
    if (le::read_u32(e) != tag) continue;
    section->tag = tag;
    section->data = view.base + le::read_u32(e + 4);
    section->size = le::read_u32(e + 8);
    section->flags = le::read_u32(e + 12);
    return kOk;
  }
  return kErrBlobMissingSection;
}

}  // namespace dpga
