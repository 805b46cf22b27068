// The .dpga container reader: a valid blob opens and its sections point at the right bytes;
// truncated, wrong-magic, wrong-version, CRC-mismatch, malformed and misaligned blobs get their
// own statuses; and 100 000 mutated / truncated blobs (half of them with the CRC recomputed so
// the structural checks are reached) never crash and never yield a section outside the buffer.
// Built natively this runs under ASan + UBSan with -DDPGA_SANITIZE=ON. The blob is built here
// byte by byte from the layout in blob_format.h (independently of the host writer).
#include <string.h>

#include "dpga/dpga.h"
#include "dpga_shared/blob_format.h"
#include "dpga_shared/crc32.h"
#include "dpga_shared/little_endian.h"
#include "dpga_shared/philox.h"
#include "harness.h"

using namespace dpga;

namespace {

constexpr uint32_t kTagA = blob::tag('W', 'G', 'T', 'S'), kTagB = blob::tag('L', 'U', 'T', 'S'),
                   kTagC = blob::tag('D', 'D', 'I', 'M');

alignas(16) uint8_t g_valid[256];
uint32_t g_valid_size = 0;
alignas(16) uint8_t g_work[256 + 16];

void seal(uint8_t* b, uint32_t total) { le::write_u32(b + blob::kOffCrc, crc32(b + blob::kCrcStart, total - blob::kCrcStart)); }

// Three sections of 40, 0 and 70 bytes at 80, 128, 128 (empty sections may share an offset).
void build_valid() {
  memset(g_valid, 0, sizeof g_valid);
  const uint32_t offsets[3] = {80, 128, 128}, sizes[3] = {40, 0, 70}, tags[3] = {kTagA, kTagB, kTagC};
  g_valid_size = 208;
  le::write_u32(g_valid + blob::kOffMagic, blob::kMagic);
  le::write_u16(g_valid + blob::kOffVersionMajor, blob::kVersionMajor);
  le::write_u16(g_valid + blob::kOffVersionMinor, 3);
  le::write_u32(g_valid + blob::kOffTotalSize, g_valid_size);
  le::write_u32(g_valid + blob::kOffSectionCount, 3);
  le::write_u32(g_valid + blob::kOffSectionTable, blob::kHeaderSize);
  for (uint32_t i = 0; i < 3; ++i) {
    uint8_t* e = g_valid + blob::kHeaderSize + 16 * i;
    le::write_u32(e, tags[i]);
    le::write_u32(e + 4, offsets[i]);
    le::write_u32(e + 8, sizes[i]);
    le::write_u32(e + 12, i);
    for (uint32_t k = 0; k < sizes[i]; ++k) g_valid[offsets[i] + k] = static_cast<uint8_t>(i * 50 + k);
  }
  seal(g_valid, g_valid_size);
}

Status open_copy(uint32_t size, BlobView* v) { return blob_open(g_work, size, v); }

void test_valid_and_distinct_statuses() {
  BlobView v;
  memcpy(g_work, g_valid, g_valid_size);
  DPGA_CHECK_EQ(open_copy(g_valid_size, &v), kOk);
  DPGA_CHECK_EQ(v.section_count, 3);
  DPGA_CHECK_EQ(v.version_minor, 3);
  BlobSection s;
  DPGA_CHECK_EQ(blob_section(v, kTagC, &s), kOk);
  DPGA_CHECK(s.data == g_work + 128 && s.size == 70 && s.flags == 2 && s.data[69] == static_cast<uint8_t>(100 + 69));
  DPGA_CHECK_EQ(blob_section(v, blob::tag('N', 'O', 'N', 'E'), &s), kErrBlobMissingSection);
  DPGA_CHECK_EQ(open_copy(g_valid_size + 7, &v), kOk);  // trailing bytes are ignored

  DPGA_CHECK_EQ(open_copy(g_valid_size - 1, &v), kErrBlobTruncated);
  DPGA_CHECK_EQ(open_copy(10, &v), kErrBlobTruncated);
  DPGA_CHECK_EQ(blob_open(nullptr, 100, &v), kErrNullPointer);
  DPGA_CHECK_EQ(blob_open(g_work + 4, g_valid_size, &v), kErrMisaligned);
  g_work[0] = 'X';
  DPGA_CHECK_EQ(open_copy(g_valid_size, &v), kErrBlobBadMagic);
  memcpy(g_work, g_valid, g_valid_size);
  le::write_u16(g_work + blob::kOffVersionMajor, 2);
  DPGA_CHECK_EQ(open_copy(g_valid_size, &v), kErrBlobBadVersion);
  memcpy(g_work, g_valid, g_valid_size);
  g_work[100] ^= 1;  // payload byte
  DPGA_CHECK_EQ(open_copy(g_valid_size, &v), kErrBlobCrcMismatch);
  memcpy(g_work, g_valid, g_valid_size);
  le::write_u32(g_work + blob::kHeaderSize + 16 + 4, 136);  // section B moved past C's start
  seal(g_work, g_valid_size);
  DPGA_CHECK_EQ(open_copy(g_valid_size, &v), kErrBlobMalformed);
  memcpy(g_work, g_valid, g_valid_size);
  le::write_u32(g_work + blob::kHeaderSize + 8, 0xFFFFFFF0u);  // huge size: 64-bit checked
  seal(g_work, g_valid_size);
  DPGA_CHECK_EQ(open_copy(g_valid_size, &v), kErrBlobMalformed);
  memcpy(g_work, g_valid, g_valid_size);
  le::write_u32(g_work + blob::kHeaderSize + 32, kTagA);  // duplicate tag
  seal(g_work, g_valid_size);
  DPGA_CHECK_EQ(open_copy(g_valid_size, &v), kErrBlobMalformed);
}

void test_mutations() {
  uint32_t counts[32] = {0};
  int32_t escapes = 0, unknown = 0;
  for (uint32_t iter = 0; iter < 100000; ++iter) {
    const Philox4x32 r = philox_block(0xB10B, iter, 5);
    memcpy(g_work, g_valid, g_valid_size);
    const uint32_t mutations = 1 + (r.v[0] & 3u);
    for (uint32_t m = 0; m < mutations; ++m) {
      const Philox4x32 q = philox_block(0xB10C, (uint64_t{iter} << 3) | m, 6);
      // Bias towards the header and table, where the interesting fields are.
      const uint32_t pos = (q.v[0] & 1u) ? q.v[1] % 80u : q.v[1] % g_valid_size;
      switch (q.v[2] % 3u) {
        case 0: g_work[pos] ^= static_cast<uint8_t>(1u << (q.v[3] & 7u)); break;
        case 1: g_work[pos] = static_cast<uint8_t>(q.v[3]); break;
        default: le::write_u32(g_work + (pos & ~3u), q.v[3]); break;
      }
    }
    if (r.v[1] & 1u) seal(g_work, g_valid_size);
    const uint32_t size = (r.v[2] % 4u == 0) ? r.v[3] % (g_valid_size + 1) : g_valid_size;
    BlobView v;
    const Status st = open_copy(size, &v);
    if (static_cast<uint32_t>(st) >= 32) { ++unknown; continue; }
    ++counts[st];
    if (st != kOk) continue;
    for (uint32_t i = 0; i < v.section_count; ++i) {
      const uint32_t t = le::read_u32(v.base + blob::kHeaderSize + 16 * i);
      BlobSection s;
      if (blob_section(v, t, &s) != kOk || s.data < g_work || s.data + s.size > g_work + size) ++escapes;
    }
  }
  DPGA_CHECK_EQ(unknown, 0);
  DPGA_CHECK_EQ(escapes, 0);
  // Every rejection path is exercised by the mutations.
  DPGA_CHECK(counts[kErrBlobTruncated] > 0 && counts[kErrBlobBadMagic] > 0 && counts[kErrBlobBadVersion] > 0 &&
             counts[kErrBlobCrcMismatch] > 0 && counts[kErrBlobMalformed] > 0 && counts[kOk] > 0);
  harness::print("mutations: ok ");
  harness::print_u32(counts[kOk]);
  harness::print(", truncated ");
  harness::print_u32(counts[kErrBlobTruncated]);
  harness::print(", bad magic ");
  harness::print_u32(counts[kErrBlobBadMagic]);
  harness::print(", bad version ");
  harness::print_u32(counts[kErrBlobBadVersion]);
  harness::print(", crc ");
  harness::print_u32(counts[kErrBlobCrcMismatch]);
  harness::print(", malformed ");
  harness::print_u32(counts[kErrBlobMalformed]);
  harness::print("\n");
}

}  // namespace

int main() {
  build_valid();
  test_valid_and_distinct_statuses();
  test_mutations();
  return harness::finish();
}
