// Linux runner for native and qemu-user builds: output to stdout; main's return is the status.
#include <time.h>
#include <unistd.h>

#include "dpga_port.h"

extern "C" void dpga_port_write(const char* text, size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(1, text, n);
    if (w <= 0) return;
    text += w;
    n -= static_cast<size_t>(w);
  }
}

extern "C" uint64_t dpga_port_ticks() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1000000000u + static_cast<uint64_t>(ts.tv_nsec);
}

extern "C" uint32_t dpga_port_tick_hz() { return 1000000000u; }
