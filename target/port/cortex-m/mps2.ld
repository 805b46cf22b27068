/* Memory map of the Arm MPS2 boards as QEMU models AN500 (Cortex-M7) and AN386 (Cortex-M4),
 * from QEMU hw/arm/mps2.c and the AN385/AN500 application notes:
 *   0x00000000  ZBT SSRAM1, 4 MiB: code + read-only data (+ a bundled model); plays the flash.
 *   0x20000000  ZBT SSRAM2&3, 4 MiB: .data, .bss (the tracker state / model arena), stack.
 * An STM32H743-class part has 2 MiB flash and 512 KiB of usable RAM for us: the build reports
 * FLASH and RAM use (dpga_report_size) so that budget is tracked against the real sizes, while
 * the emulated board has room to spare for tests. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

STACK_SIZE = DEFINED(__stack_size__) ? __stack_size__ : 64K;

ENTRY(dpga_reset_handler)

SECTIONS
{
  .text :
  {
    KEEP(*(.isr_vector))
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx :
  {
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
  } > FLASH

  .init_array :
  {
    . = ALIGN(4);
    __preinit_array_start = .;
    KEEP(*(.preinit_array))
    __preinit_array_end = .;
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
    . = ALIGN(4);
  } > FLASH

  __data_load__ = LOADADDR(.data);
  .data :
  {
    . = ALIGN(4);
    __data_start__ = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end__ = .;
  } > RAM AT > FLASH

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start__ = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    __bss_end__ = .;
  } > RAM

  /* The stack gets its own section so `size` shows it in the RAM total. */
  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    __stack_bottom__ = .;
    . = . + STACK_SIZE;
    . = ALIGN(8);
    __stack_top__ = .;
  } > RAM

  /DISCARD/ : { *(.ARM.attributes.unused) }
}
