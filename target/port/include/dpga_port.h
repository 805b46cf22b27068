// The few services a board port gives the tests and the example firmware (never the library):
// text output and the process exit status. port/linux implements them with write(2) for native
// and qemu-user runs; port/cortex-m with Arm semihosting under qemu-system-arm (and on a probe).
#ifndef DPGA_PORT_H
#define DPGA_PORT_H

#include <stddef.h>
#include <stdint.h>

extern "C" {
// Writes n bytes of text to the console (stdout / semihosting).
void dpga_port_write(const char* text, size_t n);

// A free-running tick counter for benchmarks and its rate in Hz: CLOCK_MONOTONIC nanoseconds on
// Linux; on Cortex-M the SysTick (processor clock, 24-bit, wraps counted in its interrupt),
// started by the reset handler. Under qemu-system-arm -icount shift=0 one instruction advances
// virtual time by 1 ns, so ticks convert to instructions (the bench calibrates the ratio).
uint64_t dpga_port_ticks();
uint32_t dpga_port_tick_hz();
}

#endif
