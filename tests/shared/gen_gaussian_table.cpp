// Prints the inverse-CDF table of shared/include/dpga_shared/gaussian.h (run it and paste the
// output there; test_gaussian checks the committed table equals this definition).
#include <cstdio>

#include "gaussian_table_reference.h"

int main() {
  for (int k = 0; k < 32; ++k) {
    std::printf("    /* k=%2d */", k);
    for (int s = 0; s <= 16; ++s) std::printf(" %d,", dpga::test::gaussian_table_entry(k, s));
    std::printf("\n");
  }
  return 0;
}
