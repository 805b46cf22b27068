// shared/ primitives on the target: known answers and the cross-architecture golden hashes of
// 10^5 Philox words, 10^5 Q12 Gaussians and 10^5 fixed-point operations (shared_vectors.h).
// With --print (host only) it prints the hashes, which is how the constants were made.
#include "harness.h"
#include "shared_vectors.h"

namespace {

// Start-up probes for the bare-metal port: an initialised writable global lives in .data (copied
// from flash by the reset handler) and a global constructor runs from .init_array.
int32_t g_data_probe = 0x1234567;
volatile int32_t g_constructor_input = 42;  // volatile: forces dynamic initialisation below
struct ConstructorProbe {
  ConstructorProbe() : value(g_constructor_input) {}
  int32_t value;
};
ConstructorProbe g_constructor_probe;

void test_startup() {
  DPGA_CHECK_EQ(g_data_probe, 0x1234567);
  DPGA_CHECK_EQ(g_constructor_probe.value, 42);
  g_data_probe += 1;  // writable
  DPGA_CHECK_EQ(g_data_probe, 0x1234568);
}

void test_crc32_known_answer() {
  const char msg[] = "123456789";
  DPGA_CHECK_EQ(dpga::crc32(msg, 9), 0xCBF43926u);
  DPGA_CHECK_EQ(dpga::crc32(msg, 0), 0u);
  // Chunked == one shot.
  DPGA_CHECK_EQ(dpga::crc32_update(dpga::crc32(msg, 4), msg + 4, 5), 0xCBF43926u);
}

void test_philox_known_answers() {
  // Random123 kat_vectors, philox4x32_10.
  dpga::Philox4x32 r = dpga::philox4x32_10({{0, 0, 0, 0}}, {{0, 0}});
  DPGA_CHECK_EQ(r.v[0], 0x6627e8d5u);
  DPGA_CHECK_EQ(r.v[1], 0xe169c58du);
  DPGA_CHECK_EQ(r.v[2], 0xbc57ac4cu);
  DPGA_CHECK_EQ(r.v[3], 0x9b00dbd8u);
  r = dpga::philox4x32_10({{0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu}}, {{0xffffffffu, 0xffffffffu}});
  DPGA_CHECK_EQ(r.v[0], 0x408f276du);
  DPGA_CHECK_EQ(r.v[1], 0x41c83b0eu);
  DPGA_CHECK_EQ(r.v[2], 0xa20bc7c6u);
  DPGA_CHECK_EQ(r.v[3], 0x6d5451fdu);
  r = dpga::philox4x32_10({{0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u}}, {{0xa4093822u, 0x299f31d0u}});
  DPGA_CHECK_EQ(r.v[0], 0xd16cfe09u);
  DPGA_CHECK_EQ(r.v[1], 0x94fdccebu);
  DPGA_CHECK_EQ(r.v[2], 0x5001e420u);
  DPGA_CHECK_EQ(r.v[3], 0x24126ea1u);
}

void test_fixed_point_edges() {
  using namespace dpga::fx;
  DPGA_CHECK_EQ(sat_rounding_doubling_high_mul(kInt32Min, kInt32Min), kInt32Max);
  DPGA_CHECK_EQ(sat_rounding_doubling_high_mul(1 << 30, 1 << 30), 1 << 29);
  DPGA_CHECK_EQ(rounding_divide_by_pot(5, 1), 3);    // 2.5 -> 3
  DPGA_CHECK_EQ(rounding_divide_by_pot(-5, 1), -3);  // -2.5 -> -3 (half away from zero)
  DPGA_CHECK_EQ(rounding_divide_by_pot(-4, 1), -2);
  DPGA_CHECK_EQ(rounding_divide_by_pot(7, 2), 2);    // 1.75 -> 2
  DPGA_CHECK_EQ(rounding_divide_by_pot(-7, 2), -2);
  DPGA_CHECK_EQ(saturate_to_int8(300), 127);
  DPGA_CHECK_EQ(saturate_to_int8(-300), -128);
  DPGA_CHECK_EQ(saturate_to_int16(40000), 32767);
  DPGA_CHECK_EQ(requantize(1000, 1 << 30, 0), 500);     // x 0.5
  DPGA_CHECK_EQ(requantize(1000, 1 << 30, -2), 125);    // x 0.125
  DPGA_CHECK_EQ(requantize(kInt32Max, 1 << 30, 5), 1073741824);  // left shift saturates, then x 0.5
  DPGA_CHECK_EQ(isqrt_u64(0), 0u);
  DPGA_CHECK_EQ(isqrt_u64(15), 3u);
  DPGA_CHECK_EQ(isqrt_u64(16), 4u);
  DPGA_CHECK_EQ(isqrt_u64(0xFFFFFFFFFFFFFFFFull), 0xFFFFFFFFu);
  DPGA_CHECK_EQ(count_leading_zeros_u32(1), 31);
  DPGA_CHECK_EQ(bit_length_u64(uint64_t{1} << 40), 41);
}

void test_gaussian_symmetry() {
  // Sign bit flips the sign exactly; the extreme magnitudes are the table's end points.
  DPGA_CHECK_EQ(dpga::gaussian_q16(0x12345678u), -dpga::gaussian_q16(0x92345678u));
  // u = 0x7FFFFFFF: t = 1 - 2^-32, the smallest magnitude.
  DPGA_CHECK(dpga::gaussian_q16(0x7FFFFFFFu) >= 0 && dpga::gaussian_q16(0x7FFFFFFFu) <= 2);
  DPGA_CHECK(dpga::gaussian_q16(0u) > 6 * 65536);  // w = 1: t = 2^-32, |z| ~ 6.3
}

}  // namespace

int main(int argc, char** argv) {
#if defined(__linux__)
  if (argc > 1 && argv[1][0] == '-') {
    dpga::harness::print("philox   ");
    dpga::harness::print_hex32(dpga::vectors::philox_hash());
    dpga::harness::print("\ngaussian ");
    dpga::harness::print_hex32(dpga::vectors::gaussian_hash());
    dpga::harness::print("\nfixed    ");
    dpga::harness::print_hex32(dpga::vectors::fixed_point_hash());
    dpga::harness::print("\n");
    return 0;
  }
#else
  (void)argc;
  (void)argv;
#endif
  test_startup();
  test_crc32_known_answer();
  test_philox_known_answers();
  test_fixed_point_edges();
  test_gaussian_symmetry();
  dpga::harness::check_hash(dpga::vectors::philox_hash(), dpga::vectors::kPhiloxHash, "philox_hash");
  dpga::harness::check_hash(dpga::vectors::gaussian_hash(), dpga::vectors::kGaussianHash, "gaussian_hash");
  dpga::harness::check_hash(dpga::vectors::fixed_point_hash(), dpga::vectors::kFixedPointHash, "fixed_point_hash");
  return dpga::harness::finish();
}
