// The tracker on the built-in sequence: it tracks (sanity against the known motion) and its
// output hash is the x86-64 golden value on every architecture (bit-exactness under qemu).
// --print (Linux builds) prints the hash, which is how the constant was made.
#include "harness.h"
#include "tracker_sequence.h"

int main(int argc, char** argv) {
  const dpga::vectors::TrackerSequenceResult r = dpga::vectors::run_tracker_sequence();
#if defined(__linux__)
  if (argc > 1 && argv[1][0] == '-') {
    dpga::harness::print("tracker sequence ");
    dpga::harness::print_hex32(r.hash);
    dpga::harness::print("\n");
    return 0;
  }
#else
  (void)argc;
  (void)argv;
#endif
  DPGA_CHECK_EQ(r.status, dpga::kOk);
  // Every point stays in view and tracked; >= 90 % are within 0.1 px of the truth.
  DPGA_CHECK_EQ(r.tracked, dpga::vectors::kSeqPoints * dpga::vectors::kSeqFrames);
  DPGA_CHECK(r.within_tenth * 10 >= r.tracked * 9);
  dpga::harness::print("tracked ");
  dpga::harness::print_u32(static_cast<uint32_t>(r.tracked));
  dpga::harness::print(", within 0.1 px ");
  dpga::harness::print_u32(static_cast<uint32_t>(r.within_tenth));
  dpga::harness::print("\n");
  dpga::harness::check_hash(r.hash, dpga::vectors::kTrackerSequenceHash, "tracker_sequence_hash");
  return dpga::harness::finish();
}
