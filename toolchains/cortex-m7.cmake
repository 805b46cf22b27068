# Cortex-M7 with double-precision FPU (STM32H7-class), bare metal; tests run on QEMU's mps2-an500
# with semihosting for output and exit status.
set(DPGA_CPU_FLAGS "-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard")
include(${CMAKE_CURRENT_LIST_DIR}/common/arm-none-eabi.cmake)
set(CMAKE_CROSSCOMPILING_EMULATOR ${CMAKE_CURRENT_LIST_DIR}/run-emulated.sh qemu-system-arm
    -machine mps2-an500 -cpu cortex-m7 -nographic -semihosting-config enable=on,target=native -kernel)
