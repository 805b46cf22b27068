# Shared part of the bare-metal Arm toolchains (toolchains/common: not a toolchain itself; included by cortex-m7.cmake / cortex-m4-softfp.cmake,
# which set DPGA_CPU_FLAGS first). No OS: newlib-nano only for memcpy/memset, our own startup
# (target/port/cortex-m), no exceptions/RTTI, no thread-safe statics, unused sections dropped.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(_dpga_bare "-ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-unwind-tables -fno-asynchronous-unwind-tables")
set(CMAKE_C_FLAGS_INIT "${DPGA_CPU_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT "${DPGA_CPU_FLAGS} ${_dpga_bare}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${DPGA_CPU_FLAGS} --specs=nano.specs -nostartfiles -Wl,--gc-sections")
find_program(DPGA_ARM_NM arm-none-eabi-nm)
find_program(DPGA_ARM_SIZE arm-none-eabi-size)
