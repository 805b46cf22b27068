// The .dpga blob: round trip, distinct load errors, C header.
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "dpga_shared/crc32.h"
#include "dpga_shared/little_endian.h"
#include "quant/int_reference.h"
#include "quant/model_blob.h"
#include "quant/quantize.h"
#include "quant_fixture.h"

namespace dpga::quant {
namespace {

const QuantizedModel& model() {
  static QuantizedModel m = [] {
    testing::TinyModel t;
    const fmt::Dims d = dims_of(t.cfg, t.net.variant());
    QuantizedModel q = quantize_model(t.net, t.sn, t.an, synthetic_samples(d, 2, 3), "cable");
    q.keypoint_names = {"tip", "pole"};
    q.keypoint_dynamic = {1, 0};
    q.intrinsics_q16[0] = {100 << 16, 101 << 16, 32 << 16, 24 << 16};
    return q;
  }();
  return m;
}

BlobErrorKind load_error(const std::vector<uint8_t>& b) {
  try {
    parse_blob(b.data(), b.size());
  } catch (const BlobError& e) {
    return e.kind();
  }
  ADD_FAILURE() << "blob accepted";
  return BlobErrorKind::kMalformed;
}

void refresh_crc(std::vector<uint8_t>& b) {
  le::write_u32(b.data() + fmt::off::kCrc, crc32(b.data() + fmt::kCrcStart, b.size() - fmt::kCrcStart));
}

TEST(ModelBlob, RoundTripIsExact) {
  const std::vector<uint8_t> b = serialize_blob(model());
  EXPECT_EQ(le::read_u32(b.data()), fmt::kMagic);
  const QuantizedModel back = parse_blob(b.data(), b.size());
  EXPECT_EQ(back.sections.size(), model().sections.size());
  for (const auto& [id, s] : model().sections) {
    EXPECT_EQ(back.at(id), s.values) << section_name(id);
  }
  EXPECT_EQ(back.task, "cable");
  EXPECT_EQ(back.camera_names[0], "front");
  EXPECT_EQ(back.keypoint_names[1], "pole");
  EXPECT_EQ(back.keypoint_dynamic[0], 1);
  EXPECT_EQ(back.intrinsics_q16[0][1], 101 << 16);
  EXPECT_EQ(serialize_blob(back), b);
  // Every section is 16-aligned and inside the blob.
  const uint32_t n = le::read_u32(b.data() + fmt::off::kSectionCount);
  for (uint32_t i = 0; i < n; ++i) {
    const uint8_t* t = b.data() + fmt::kHeaderBytes + 16 * i;
    EXPECT_EQ(le::read_u32(t + 8) % 16, 0u);
    EXPECT_LE(le::read_u32(t + 8) + le::read_u32(t + 12), b.size());
  }
}

TEST(ModelBlob, DistinctErrorsForTruncationVersionAndCrc) {
  const std::vector<uint8_t> b = serialize_blob(model());
  for (size_t cut : {size_t(0), size_t(10), size_t(500), b.size() / 2, b.size() - 1}) {
    std::vector<uint8_t> t(b.begin(), b.begin() + cut);
    EXPECT_EQ(load_error(t), BlobErrorKind::kTruncated) << cut;
  }
  std::vector<uint8_t> v = b;
  le::write_u32(v.data() + fmt::off::kVersion, fmt::kVersion + 1);
  EXPECT_EQ(load_error(v), BlobErrorKind::kBadVersion);
  std::vector<uint8_t> c = b;
  c[b.size() - 3] ^= 0x10;
  EXPECT_EQ(load_error(c), BlobErrorKind::kCrcMismatch);
  std::vector<uint8_t> m = b;
  m[0] = 'X';
  EXPECT_EQ(load_error(m), BlobErrorKind::kBadMagic);
  // Structurally wrong but with a valid CRC: malformed.
  std::vector<uint8_t> d = b;
  le::write_i32(d.data() + fmt::off::kHeads, 3);  // d_model 16 is not divisible by 3
  refresh_crc(d);
  EXPECT_EQ(load_error(d), BlobErrorKind::kMalformed);
  std::vector<uint8_t> o = b;
  le::write_u32(o.data() + fmt::kHeaderBytes + 16 * 3 + 8, le::read_u32(o.data() + fmt::kHeaderBytes + 16 * 3 + 8) + 4);
  refresh_crc(o);
  EXPECT_EQ(load_error(o), BlobErrorKind::kMalformed);
}

TEST(ModelBlob, ParameterRangesAreChecked) {
  // A shift outside [-31, 30] (with a correct CRC) is malformed, not undefined arithmetic later.
  for (uint32_t role : {fmt::kShift, fmt::kMult}) {
    QuantizedModel m = model();
    m.at(fmt::section_id(1, fmt::enc::kStem, role))[0] = role == fmt::kShift ? 40 : 12345;
    const std::vector<uint8_t> b = serialize_blob(m);
    EXPECT_EQ(load_error(b), BlobErrorKind::kMalformed) << role;
  }
  QuantizedModel m = model();
  m.at(fmt::section_id(fmt::kGlobal, fmt::glob::kDdim, fmt::kTable))[0] = int64_t{1} << 50;
  EXPECT_EQ(load_error(serialize_blob(m)), BlobErrorKind::kMalformed);
}

TEST(ModelBlob, RefusesValuesThatDoNotFitTheirType) {
  QuantizedModel m = model();
  m.at(fmt::section_id(1, fmt::enc::kStem, fmt::kWeights))[0] = 300;
  EXPECT_THROW(serialize_blob(m), Error);
}

TEST(ModelBlob, CHeaderHoldsTheBlobAndArena) {
  const std::vector<uint8_t> b = serialize_blob(model());
  const std::string path = ::testing::TempDir() + "/dpga_model_test.h";
  write_c_header(path, "kTinyModel", b);
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string s = ss.str();
  EXPECT_NE(s.find("alignas(16) const uint8_t kTinyModel[]"), std::string::npos);
  EXPECT_NE(s.find("#define kTinyModel_BYTES " + std::to_string(b.size()) + "u"), std::string::npos);
  EXPECT_NE(s.find("#define kTinyModel_ARENA_BYTES " + std::to_string(fmt::arena_bytes(model().dims)) + "u"),
            std::string::npos);
  EXPECT_THROW(write_c_header(path, "9bad", b), Error);
}

}  // namespace
}  // namespace dpga::quant

namespace dpga::quant {
namespace {

// Deterministic mutation loop: random byte flips / truncations (CRC refreshed half of the time
// so mutations reach the structural checks) are rejected with a BlobError or, when accepted,
// run through the integer reference without failure (values are only ever clamped).
TEST(ModelBlob, MutatedBlobsAreRejectedOrRunCleanly) {
  const std::vector<uint8_t> good = serialize_blob(model());
  uint64_t s = 12345;
  auto next = [&] { s = s * 6364136223846793005ull + 1442695040888963407ull; return static_cast<uint32_t>(s >> 33); };
  std::vector<uint8_t> img(static_cast<size_t>(model().dims.image_width) * model().dims.image_height * 3, 77);
  int rejected = 0, accepted = 0;
  for (int i = 0; i < 400; ++i) {
    std::vector<uint8_t> b = good;
    const int flips = 1 + next() % 4;
    for (int f = 0; f < flips; ++f) {
      // Header / table bytes half of the time, anywhere otherwise.
      const size_t limit = next() % 2 ? std::min<size_t>(b.size(), fmt::kHeaderBytes + 16 * 40) : b.size();
      b[next() % limit] ^= static_cast<uint8_t>(1u << (next() % 8));
    }
    if (next() % 8 == 0) b.resize(next() % b.size());
    if (next() % 2 && b.size() > 16) refresh_crc(b);
    try {
      const QuantizedModel m = parse_blob(b.data(), b.size());
      const IntReference ref(m);
      const FrameTrace t = ref.encode_frame(img.data());
      ++accepted;
      EXPECT_EQ(t.cameras.size(), 1u);
    } catch (const BlobError&) {
      ++rejected;
    }
  }
  EXPECT_GT(rejected, 100);
  EXPECT_GT(accepted, 10);
}

}  // namespace
}  // namespace dpga::quant
