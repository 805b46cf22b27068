#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "policy/checkpoint.h"
#include "util/atomic_file.h"
#include "util/error.h"

using namespace dpga;
using namespace dpga::policy;

namespace {
std::string tmpdir() {
  auto d = std::filesystem::temp_directory_path() / ("dpga_ckpt_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d.string();
}
Checkpoint sample() {
  Checkpoint c;
  c.meta = {{"step", 42}, {"variant", "default"}};
  c.tensors.push_back({"w", {2, 3}, {1, 2, 3, 4, 5, 6}});
  c.tensors.push_back({"b", {3}, {-1, 0.5f, 7}});
  return c;
}
std::string error_of(const std::string& p) {
  try {
    load_checkpoint(p);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Checkpoint, RoundTrip) {
  const std::string p = tmpdir() + "/a.ckpt";
  save_checkpoint(p, sample());
  Checkpoint c = load_checkpoint(p);
  EXPECT_EQ(c.meta["step"], 42);
  EXPECT_EQ(c.at("w").data, sample().tensors[0].data);
  EXPECT_EQ(c.at("b").dims, std::vector<uint64_t>{3});
  EXPECT_THROW(c.at("missing"), Error);
  EXPECT_FALSE(std::filesystem::exists(temp_path_for(p)));
}

TEST(Checkpoint, TruncatedCorruptAndForeignFilesAreRefused) {
  const std::string d = tmpdir();
  save_checkpoint(d + "/good.ckpt", sample());
  std::vector<uint8_t> bytes = read_file_bytes(d + "/good.ckpt");
  write_file_atomically(d + "/trunc.ckpt", std::vector<uint8_t>(bytes.begin(), bytes.begin() + bytes.size() / 2));
  EXPECT_NE(error_of(d + "/trunc.ckpt").find("truncated or corrupt"), std::string::npos);
  std::vector<uint8_t> flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x40;
  write_file_atomically(d + "/flip.ckpt", flipped);
  EXPECT_NE(error_of(d + "/flip.ckpt").find("checksum"), std::string::npos);
  write_file_atomically(d + "/foreign.ckpt", std::string("hello, this is not a checkpoint at all"));
  EXPECT_NE(error_of(d + "/foreign.ckpt").find("not a dpga checkpoint"), std::string::npos);
  EXPECT_NE(error_of(d + "/absent.ckpt").find("cannot open"), std::string::npos);
}

TEST(Checkpoint, UnwritableDestinationKeepsNothingHalfWritten) {
  EXPECT_THROW(save_checkpoint("/nonexistent-dir/x.ckpt", sample()), Error);
}
