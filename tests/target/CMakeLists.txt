# Target-library tests: built natively and with every toolchain; cross builds run through the
# toolchain's CMAKE_CROSSCOMPILING_EMULATOR (qemu-user / qemu-system-arm). Self-made harness
# (harness.h): each binary prints "N passed, M failed" and exits non-zero on failure; 77 = skipped.
function(dpga_target_test name)
  dpga_target_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${DPGA_ROOT})
  set_tests_properties(${name} PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS "target"
    PASS_REGULAR_EXPRESSION " passed, 0 failed" FAIL_REGULAR_EXPRESSION "FAIL|SKIP")
endfunction()

file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${_tests})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "^test_" "" stem ${stem})
  dpga_target_test(target_test_${stem} SOURCES ${src})
endforeach()

# The bit-exactness test links the shipped model and its golden vectors (tests/golden/README.md);
# -DDPGA_GOLDEN_MODEL=... -DDPGA_GOLDEN_VECTORS=... check another pair.
if(TARGET target_test_golden)
  if(NOT DPGA_GOLDEN_MODEL)
    set(DPGA_GOLDEN_MODEL ${DPGA_ROOT}/models/m7_ring.dpga)
    set(DPGA_GOLDEN_VECTORS ${DPGA_ROOT}/tests/golden/m7_ring.golden)
  endif()
  target_compile_definitions(target_test_golden PRIVATE DPGA_GOLDEN_MODEL="${DPGA_GOLDEN_MODEL}"
                             DPGA_GOLDEN_VECTORS="${DPGA_GOLDEN_VECTORS}")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/test_golden.cpp PROPERTIES
                              OBJECT_DEPENDS "${DPGA_GOLDEN_MODEL};${DPGA_GOLDEN_VECTORS}")
endif()

# The same replay for the dp family (format version 3): a tiny random-init dp and mop-point model
# with golden vectors on synthetic frames (tests/golden/README.md, "dp family"), and the tiny dp
# with the int16 U-Net (format version 4).
foreach(_v dp mop_point dp_s16)
  dpga_target_test(target_test_golden_${_v} SOURCES test_golden.cpp)
  target_compile_definitions(target_test_golden_${_v} PRIVATE
    DPGA_GOLDEN_MODEL="${DPGA_ROOT}/tests/golden/tiny_${_v}.dpga"
    DPGA_GOLDEN_VECTORS="${DPGA_ROOT}/tests/golden/tiny_${_v}.golden")
endforeach()
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/test_golden.cpp PROPERTIES OBJECT_DEPENDS
  "${DPGA_GOLDEN_MODEL};${DPGA_GOLDEN_VECTORS};${DPGA_ROOT}/tests/golden/tiny_dp.dpga;${DPGA_ROOT}/tests/golden/tiny_dp.golden;${DPGA_ROOT}/tests/golden/tiny_mop_point.dpga;${DPGA_ROOT}/tests/golden/tiny_mop_point.golden;${DPGA_ROOT}/tests/golden/tiny_dp_s16.dpga;${DPGA_ROOT}/tests/golden/tiny_dp_s16.golden")

# The example firmware is a test too: it must run to the end and print its hash line.
if(TARGET dpga_example_firmware)
  add_test(NAME target_example_firmware COMMAND dpga_example_firmware WORKING_DIRECTORY ${DPGA_ROOT})
  set_tests_properties(target_example_firmware PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77
    LABELS "target" PASS_REGULAR_EXPRESSION "firmware hash 0x[0-9a-f]+ ok")
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/nm/CMakeLists.txt)
  add_subdirectory(nm)
endif()

# Speed figures on Cortex-M: the bench under the same emulator plus -icount shift=0 (1 virtual ns
# per instruction), failing if a tracker step exceeds its instruction budget.
if(DPGA_PORT STREQUAL "cortex-m" AND TARGET dpga_bench_firmware)
  set(_emu ${CMAKE_CROSSCOMPILING_EMULATOR})
  list(FIND _emu "-kernel" _k)
  if(_k GREATER -1)
    list(INSERT _emu ${_k} -icount shift=0)
    add_test(NAME target_bench_firmware COMMAND ${_emu} $<TARGET_FILE:dpga_bench_firmware>)
    set_tests_properties(target_bench_firmware PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 LABELS "target;bench"
      PASS_REGULAR_EXPRESSION "bench done" FAIL_REGULAR_EXPRESSION "FAIL|SKIP")
  endif()
  # Flash: the bench firmware (library + startup + newlib + the bundled model) within 2 MiB.
  get_filename_component(_bin ${CMAKE_CXX_COMPILER} DIRECTORY)
  find_program(DPGA_ARM_SIZE NAMES arm-none-eabi-size HINTS ${_bin} REQUIRED)
  add_test(NAME target_flash_budget COMMAND ${CMAKE_COMMAND} -DSIZE=${DPGA_ARM_SIZE}
    -DELF=$<TARGET_FILE:dpga_bench_firmware> -DLIMIT=2097152 -P ${CMAKE_CURRENT_SOURCE_DIR}/flash_budget.cmake)
  set_tests_properties(target_flash_budget PROPERTIES TIMEOUT 60 LABELS "target")
  # The example firmware (what a user starts from) bundles the shipped model too.
  if(TARGET dpga_example_firmware)
    add_test(NAME target_flash_budget_example COMMAND ${CMAKE_COMMAND} -DSIZE=${DPGA_ARM_SIZE}
      -DELF=$<TARGET_FILE:dpga_example_firmware> -DLIMIT=2097152 -P ${CMAKE_CURRENT_SOURCE_DIR}/flash_budget.cmake)
    set_tests_properties(target_flash_budget_example PROPERTIES TIMEOUT 60 LABELS "target")
  endif()
endif()
