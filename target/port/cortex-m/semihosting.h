// Arm semihosting (BKPT 0xAB on M-profile): QEMU with -semihosting-config enable=on,target=native
// and debug probes implement it. Only what the port needs.
#ifndef DPGA_PORT_CORTEX_M_SEMIHOSTING_H
#define DPGA_PORT_CORTEX_M_SEMIHOSTING_H

#include <stdint.h>

namespace dpga {
namespace semihosting {

constexpr uint32_t kSysWrite0 = 0x04;          // write a NUL-terminated string
constexpr uint32_t kSysExitExtended = 0x20;    // exit with (reason, status) block
constexpr uint32_t kAdpStoppedApplicationExit = 0x20026;

inline uint32_t call(uint32_t op, const void* arg) {
  register uint32_t r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

[[noreturn]] inline void exit(int status) {
  const uint32_t block[2] = {kAdpStoppedApplicationExit, static_cast<uint32_t>(status)};
  for (;;) call(kSysExitExtended, block);
}

}  // namespace semihosting
}  // namespace dpga

#endif
