// Golden vectors: the committed file reproduces from the committed model with the integer
// reference (so the target's bit-exactness test compares against what this reference computes),
// and the container round-trips.
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "dpga_shared/crc32.h"
#include "quant/golden.h"
#include "quant/int_reference.h"
#include "quant/model_blob.h"

namespace dpga::quant {
namespace {

const char* kModel = "tests/golden/m7_random.dpga";
const char* kGolden = "tests/golden/m7_random.golden";

std::vector<uint8_t> read_all(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

TEST(Golden, ContainerRoundTripAndCorruption) {
  GoldenSet g;
  g["a"] = GoldenArray{fmt::kI8, {-128, 0, 127}};
  g["b/c"] = GoldenArray{fmt::kI64, {INT64_MIN, 5}};
  g["d"] = GoldenArray{fmt::kU16, {65535}};
  std::vector<uint8_t> b = serialize_golden(g);
  const GoldenSet back = parse_golden(b);
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back.at("a").values, g["a"].values);
  EXPECT_EQ(back.at("b/c").values, g["b/c"].values);
  EXPECT_EQ(back.at("d").values, g["d"].values);
  b[12] ^= 1;
  EXPECT_THROW(parse_golden(b), Error);
}

TEST(Golden, CommittedVectorsReproduceFromTheCommittedModel) {
  const std::vector<uint8_t> blob = read_all(kModel);
  ASSERT_FALSE(blob.empty()) << kModel << " missing (see tests/golden/README.md)";
  const GoldenSet committed = read_golden_file(kGolden);
  ASSERT_EQ(committed.at("model/crc32").values[0], static_cast<int64_t>(crc32(blob.data(), blob.size())));
  const QuantizedModel m = parse_blob(blob.data(), blob.size());
  GoldenOptions opt;
  opt.cases = static_cast<int>(committed.at("meta/cases").values[0]);
  opt.frames = static_cast<int>(committed.at("meta/frames").values[0]);
  EXPECT_GE(opt.cases, 20);
  // Regenerate a prefix (3 cases) to keep the test fast; the full file is made by the same code.
  GoldenOptions small = opt;
  small.cases = 3;
  const GoldenSet now = make_golden(m, blob, small);
  for (const auto& [name, a] : now) {
    if (name.rfind("meta/", 0) == 0) continue;
    ASSERT_TRUE(committed.count(name)) << name;
    EXPECT_EQ(committed.at(name).values, a.values) << name;
    EXPECT_EQ(committed.at(name).dtype, a.dtype) << name;
  }
  // Cases with overrides exist, and the actions are not all equal (a live graph).
  EXPECT_FALSE(committed.at("case01/override_mask").values.empty());
  EXPECT_NE(committed.at("case00/actions_q16").values, committed.at("case01/actions_q16").values);
}

}  // namespace
}  // namespace dpga::quant
