// Loader robustness: a deterministic mutation loop over a small random-weight blob (truncations,
// byte flips with and without a repaired CRC, header fields, section table entries, parameter
// records). Every mutant must be rejected with one of the blob statuses or accepted; accepted
// mutants run a full policy step (guard bytes after the arena checked). 100 000 mutants natively
// (run it in the -DDPGA_SANITIZE=ON build for ASan + UBSan); fewer under the emulators.
#include <string.h>

#include "dpga/dpga.h"
#include "harness.h"
#include "random_model.h"

namespace {

using namespace dpga;

#if defined(__x86_64__)
constexpr uint32_t kMutants = 100000;
#else
constexpr uint32_t kMutants = 3000;
#endif
constexpr uint32_t kCapacity = 48 * 1024;
constexpr uint32_t kArena = 8 * 1024, kGuard = 64;
alignas(16) uint8_t g_base[kCapacity];
alignas(16) uint8_t g_blob[kCapacity];
alignas(16) uint8_t g_arena[kArena + kGuard];
uint8_t g_tracker[16 * 1024];
uint8_t g_rgb[16 * 16 * 3];

fmt::Dims fuzz_dims() {
  fmt::Dims d = test::tiny_dims(fmt::kVariantDefault);
  d.d_model = 8; d.ffn_dim = 8; d.stage_widths[0] = 4; d.stage_widths[1] = 8; d.down_dims[0] = 4; d.down_dims[1] = 8;
  d.groups = 2; d.image_width = 16; d.image_height = 16; d.state_dim = 2;
  return d;
}

}  // namespace

int main() {
  const fmt::Dims d = fuzz_dims();
  const uint32_t n = test::build_random_blob(d, 3, g_base, kCapacity);
  DPGA_CHECK(n > 0);
  DPGA_CHECK(fmt::arena_bytes(d) <= kArena);
  Model base;
  DPGA_CHECK_EQ(model_init(&base, g_base, n, g_arena, kArena), kOk);
  if (harness::counts().failed != 0) return harness::finish();
  for (uint32_t i = 0; i < sizeof g_rgb; ++i) g_rgb[i] = uint8_t(i * 7 + (i >> 5));
  test::Rng rng(99);
  uint32_t by_status[32] = {0};
  uint32_t bad_status = 0, accepted_runs = 0, guard_broken = 0;
  const uint32_t table = fmt::kHeaderBytes, count = base.section_count;
  for (uint32_t it = 0; it < kMutants; ++it) {
    memcpy(g_blob, g_base, n);
    uint32_t size = n;
    const uint32_t kind = rng.next() % 8;
    bool fix = false;
    switch (kind) {
      case 0:  // truncation
        size = rng.next() % n;
        break;
      case 1:  // a header word (dims, counts, sizes) to a random or boundary value
      case 2: {
        const uint32_t off = 4 * (rng.next() % 64);
        const uint32_t vals[6] = {0, 1, 0xFFFFFFFFu, 0x80000000u, 0x7FFFFFFFu, rng.next()};
        le::write_u32(g_blob + off, vals[rng.next() % 6]);
        fix = off >= fmt::kCrcStart && (rng.next() & 1);
        break;
      }
      case 3: {  // a section table field
        const uint32_t e = table + 16 * (rng.next() % count) + 4 * (rng.next() % 4);
        le::write_u32(g_blob + e, (rng.next() & 1) ? rng.next() : le::read_u32(g_blob + e) + (rng.next() % 33) - 16);
        fix = true;
        break;
      }
      case 4:
      case 5: {  // random bytes anywhere after the CRC field, CRC repaired
        const uint32_t flips = 1 + rng.next() % 4;
        for (uint32_t f = 0; f < flips; ++f) g_blob[16 + rng.next() % (n - 16)] ^= uint8_t(1 + rng.next() % 255);
        fix = true;
        break;
      }
      case 6: {  // a word inside some section's data (parameter records, tables), CRC repaired
        const uint32_t e = table + 16 * (rng.next() % count);
        const uint32_t off = le::read_u32(g_base + e + 8), bytes = le::read_u32(g_base + e + 12);
        if (bytes >= 4) {
          const uint32_t at = off + 4 * (rng.next() % (bytes / 4));
          const uint32_t vals[5] = {0x80000000u, 0x7FFFFFFFu, 31, uint32_t(-32), rng.next()};
          le::write_u32(g_blob + at, vals[rng.next() % 5]);
        }
        fix = true;
        break;
      }
      default:  // random flips, CRC left as is
        g_blob[rng.next() % n] ^= uint8_t(1 + rng.next() % 255);
        break;
    }
    if (fix) test::fix_crc(g_blob);
    Model m;
    const Status s = model_init(&m, g_blob, size, g_arena, kArena);
    if (s == kOk || (s >= kErrBlobTruncated && s <= kErrBlobMalformed)) ++by_status[s];
    else ++bad_status;
    if (s == kOk && accepted_runs < 64 && m.blob_bytes == n) {
      // Accepted (weights or tables changed): a full step must stay inside the arena.
      memset(g_arena + kArena, 0xA5, kGuard);
      Policy pol;
      if (policy_init(&pol, &m, g_tracker, sizeof g_tracker) == kOk) {
        int32_t state[2] = {int32_t(rng.next()), int32_t(rng.next())};
        const uint8_t* frames[1] = {g_rgb};
        int32_t actions[8 * 3];
        PolicyOutput out;
        memset(&out, 0, sizeof out);
        out.actions = actions;
        policy_step(&pol, PolicyInput{frames, state, rng.next()}, &out);
        for (uint32_t g = 0; g < kGuard; ++g) guard_broken += g_arena[kArena + g] != 0xA5;
        ++accepted_runs;
      }
    }
  }
  harness::print("mutants ");
  harness::print_u32(kMutants);
  const char* names[5] = {" truncated ", " bad-magic ", " bad-version ", " crc ", " malformed "};
  for (int s = 0; s < 5; ++s) {
    harness::print(names[s]);
    harness::print_u32(by_status[16 + s]);
  }
  harness::print(" accepted ");
  harness::print_u32(by_status[0]);
  harness::print("\n");
  DPGA_CHECK_EQ(bad_status, 0);
  DPGA_CHECK_EQ(guard_broken, 0);
  for (int s = 16; s <= 20; ++s) DPGA_CHECK(by_status[s] > 0);  // every rejection class reached
  return harness::finish();
}
