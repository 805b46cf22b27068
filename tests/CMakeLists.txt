# Tests mirror the source tree: tests/host/<room>/ for host rooms, tests/target/ for the target
# library (built natively and with every cross toolchain; cross runs go through the emulator the
# toolchain file sets as CMAKE_CROSSCOMPILING_EMULATOR).
if(DPGA_BUILD_HOST)
  find_package(GTest REQUIRED)
  add_subdirectory(host)
endif()
dpga_add_subdirs(target shared)
