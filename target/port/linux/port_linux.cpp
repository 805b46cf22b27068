// Linux runner for native and qemu-user builds: output to stdout; main's return is the status.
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
