# Cortex-M4 built with -mfloat-abi=soft: any floating point would need __aeabi_f*/__aeabi_d*
# helpers, which the nm test (tests/target) forbids, proving the library is integer-only.
# Tests run on QEMU's mps2-an386 (Cortex-M4) with semihosting.
set(DPGA_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfloat-abi=soft")
include(${CMAKE_CURRENT_LIST_DIR}/common/arm-none-eabi.cmake)
set(CMAKE_CROSSCOMPILING_EMULATOR ${CMAKE_CURRENT_LIST_DIR}/run-emulated.sh qemu-system-arm
    -machine mps2-an386 -cpu cortex-m4 -nographic -semihosting-config enable=on,target=native -kernel)
