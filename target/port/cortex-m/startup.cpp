// Minimal Cortex-M startup for the mps2 boards (QEMU mps2-an500 / mps2-an386): vector table,
// reset handler (FPU on if the build uses it, copy .data, zero .bss, run constructors, main),
// exit through semihosting with main's status, and fault handlers that report and exit(3) so a
// crashing test fails instead of hanging.
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "dpga_port.h"
#include "semihosting.h"

extern "C" {
// Symbols from mps2.ld.
extern uint32_t __data_load__[], __data_start__[], __data_end__[];
extern uint32_t __bss_start__[], __bss_end__[];
extern uint32_t __stack_top__[];
extern void (*__preinit_array_start[])();
extern void (*__preinit_array_end[])();
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();

int main();
void dpga_reset_handler();
void dpga_reset_c();
void dpga_fault_handler();
void dpga_default_handler();
void dpga_systick_handler();
}

namespace {
// SysTick registers (ARMv7-M architecture, System Control Space).
volatile uint32_t* const kSystCsr = reinterpret_cast<volatile uint32_t*>(0xE000E010u);
volatile uint32_t* const kSystRvr = reinterpret_cast<volatile uint32_t*>(0xE000E014u);
volatile uint32_t* const kSystCvr = reinterpret_cast<volatile uint32_t*>(0xE000E018u);
volatile uint32_t* const kIcsr = reinterpret_cast<volatile uint32_t*>(0xE000ED04u);
constexpr uint32_t kIcsrPendStSet = 1u << 26;
constexpr uint32_t kSysTickReload = 0x00FFFFFFu;
volatile uint32_t g_systick_wraps = 0;
// The mps2 boards' processor clock as QEMU models it (SYSCLK, hw/arm/mps2.c).
constexpr uint32_t kCoreClockHz = 25000000u;
}  // namespace

extern "C" void dpga_systick_handler() { g_systick_wraps = g_systick_wraps + 1; }

extern "C" uint64_t dpga_port_ticks() {
  uint32_t wraps, value;
  bool pending;
  do {
    wraps = g_systick_wraps;
    value = *kSystCvr;
    pending = (*kIcsr & kIcsrPendStSet) != 0;
  } while (wraps != g_systick_wraps);
  // The counter reloaded but its interrupt has not run yet: count that wrap here.
  if (pending && value > kSysTickReload / 2) ++wraps;
  return (static_cast<uint64_t>(wraps) << 24) + (kSysTickReload - (value & kSysTickReload));
}

extern "C" uint32_t dpga_port_tick_hz() { return kCoreClockHz; }

extern "C" void dpga_port_write(const char* text, size_t n) {
  char chunk[129];
  while (n > 0) {
    const size_t k = n < 128 ? n : 128;
    memcpy(chunk, text, k);
    chunk[k] = 0;
    dpga::semihosting::call(dpga::semihosting::kSysWrite0, chunk);
    text += k;
    n -= k;
  }
}

// The FPU must be on before any compiler-generated FP register use, so the first instructions
// are assembly: CPACR (0xE000ED88) |= CP10/CP11 full access, then the C part.
extern "C" __attribute__((naked, noreturn)) void dpga_reset_handler() {
#if defined(__ARM_FP)
  __asm__ volatile(
      "ldr r0, =0xE000ED88\n"
      "ldr r1, [r0]\n"
      "orr r1, r1, #(0xF << 20)\n"
      "str r1, [r0]\n"
      "dsb\n"
      "isb\n"
      "b dpga_reset_c\n");
#else
  __asm__ volatile("b dpga_reset_c\n");
#endif
}

extern "C" __attribute__((noreturn, used)) void dpga_reset_c() {
  const size_t data_bytes = static_cast<size_t>(reinterpret_cast<uint8_t*>(__data_end__) -
                                                reinterpret_cast<uint8_t*>(__data_start__));
  if (data_bytes != 0 && reinterpret_cast<uintptr_t>(__data_load__) != reinterpret_cast<uintptr_t>(__data_start__)) memcpy(__data_start__, __data_load__, data_bytes);
  memset(__bss_start__, 0, static_cast<size_t>(reinterpret_cast<uint8_t*>(__bss_end__) -
                                               reinterpret_cast<uint8_t*>(__bss_start__)));
  for (void (**f)() = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (void (**f)() = __init_array_start; f < __init_array_end; ++f) (*f)();
  *kSystRvr = kSysTickReload;
  *kSystCvr = 0;
  *kSystCsr = 7u;  // enable, interrupt on wrap, processor clock
  while (*kSystCvr == 0) {
  }  // first reload: from here ticks count up from ~0
  g_systick_wraps = 0;
  const int status = main();
  dpga::semihosting::exit(status);
}

extern "C" __attribute__((noreturn)) void dpga_fault_handler() {
  static const char kMsg[] = "dpga port: hard fault\n";
  dpga_port_write(kMsg, sizeof kMsg - 1);
  dpga::semihosting::exit(3);
}

extern "C" __attribute__((noreturn)) void dpga_default_handler() {
  static const char kMsg[] = "dpga port: unexpected interrupt\n";
  dpga_port_write(kMsg, sizeof kMsg - 1);
  dpga::semihosting::exit(4);
}

using Handler = void (*)();
// 16 system exceptions; the boards' external interrupts are never enabled by the tests.
__attribute__((section(".isr_vector"), used)) const Handler kVectorTable[16] = {
    reinterpret_cast<Handler>(__stack_top__),
    dpga_reset_handler,
    dpga_default_handler,  // NMI
    dpga_fault_handler,    // HardFault
    dpga_fault_handler,    // MemManage
    dpga_fault_handler,    // BusFault
    dpga_fault_handler,    // UsageFault
    nullptr, nullptr, nullptr, nullptr,
    dpga_default_handler,  // SVCall
    dpga_default_handler,  // DebugMonitor
    nullptr,
    dpga_default_handler,  // PendSV
    dpga_systick_handler,  // SysTick
};
