// The host writer (shared/include/dpga_shared/blob_writer.h) and the target reader agree: what
// write_blob produces opens with blob_open, sections come back byte for byte and aligned, and
// the writer's own corruptions are told apart.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "dpga/dpga.h"
#include "dpga_shared/blob_writer.h"

namespace {

// Copies into a 16-byte aligned buffer, as a firmware's alignas(16) array would be.
struct Aligned {
  explicit Aligned(const std::vector<uint8_t>& b) : storage(b.size() + 16) {
    const uintptr_t a = reinterpret_cast<uintptr_t>(storage.data());
    data = storage.data() + ((16 - (a & 15)) & 15);
    std::memcpy(data, b.data(), b.size());
    size = b.size();
  }
  std::vector<uint8_t> storage;
  uint8_t* data;
  size_t size;
};

}  // namespace

TEST(BlobWriter, RoundTripThroughTheTargetReader) {
  using namespace dpga::blob;
  std::vector<SectionData> sections = {{tag('W', 'G', 'T', 'S'), 1, std::vector<uint8_t>(1000, 7)},
                                       {tag('E', 'M', 'P', 'T'), 0, {}},
                                       {tag('L', 'U', 'T', 'S'), 2, {1, 2, 3}}};
  for (size_t i = 0; i < sections[0].bytes.size(); ++i) sections[0].bytes[i] = static_cast<uint8_t>(i * 13);
  const std::vector<uint8_t> blob = write_blob(sections);
  EXPECT_EQ(blob.size() % 16, 0u);
  Aligned a(blob);
  dpga::BlobView v;
  ASSERT_EQ(dpga::blob_open(a.data, a.size, &v), dpga::kOk);
  EXPECT_EQ(v.section_count, 3u);
  for (const SectionData& s : sections) {
    dpga::BlobSection out;
    ASSERT_EQ(dpga::blob_section(v, s.tag, &out), dpga::kOk);
    EXPECT_EQ(out.flags, s.flags);
    ASSERT_EQ(out.size, s.bytes.size());
    EXPECT_EQ(reinterpret_cast<uintptr_t>(out.data) % 16, 0u);
    EXPECT_TRUE(std::equal(s.bytes.begin(), s.bytes.end(), out.data));
  }
  // Wrong major version from the writer, truncation, and a resealed structural error.
  Aligned wrong(write_blob(sections, 2, 0));
  EXPECT_EQ(dpga::blob_open(wrong.data, wrong.size, &v), dpga::kErrBlobBadVersion);
  EXPECT_EQ(dpga::blob_open(a.data, a.size - 1, &v), dpga::kErrBlobTruncated);
  std::vector<uint8_t> bad = blob;
  bad[kHeaderSize + 4] = 8;  // first section offset no longer 16-aligned
  reseal_blob(&bad);
  Aligned b(bad);
  EXPECT_EQ(dpga::blob_open(b.data, b.size, &v), dpga::kErrBlobMalformed);
  EXPECT_THROW(write_blob(std::vector<SectionData>(kMaxSections + 1)), std::invalid_argument);
}
