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
}

#endif
