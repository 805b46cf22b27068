# No-heap / no-float check on the Cortex-M4 soft-float build: with -mfloat-abi=soft any float or
# double arithmetic becomes a call to an __aeabi_f* / __aeabi_d* / __aeabi_*2f / __aeabi_*2d
# helper, and any allocation or exception support shows up as malloc/new/delete/__cxa_*.
# target_nm_no_heap_no_float scans the library archive and the linked example firmware;
# target_nm_detects_violations proves the scan works on a deliberately bad fixture.
if(NOT DPGA_PORT STREQUAL "cortex-m" OR NOT CMAKE_CXX_FLAGS MATCHES "-mfloat-abi=soft")
  return()
endif()
if(NOT DPGA_ARM_NM)
  message(WARNING "arm-none-eabi-nm not found: the nm tests are skipped")
  return()
endif()

add_library(dpga_nm_bad_fixture STATIC bad_fixture.cpp)
target_compile_options(dpga_nm_bad_fixture PRIVATE -fno-exceptions -fno-rtti)
set(_check ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.cmake)

add_test(NAME target_nm_no_heap_no_float
  COMMAND ${CMAKE_COMMAND} -DNM=${DPGA_ARM_NM} -DEXPECT=clean
    "-DFILES=$<TARGET_FILE:dpga_target>;$<TARGET_FILE:dpga_example_firmware>;$<TARGET_FILE:dpga_bench_firmware>" -P ${_check})
add_test(NAME target_nm_detects_violations
  COMMAND ${CMAKE_COMMAND} -DNM=${DPGA_ARM_NM} -DEXPECT=violations
    "-DFILES=$<TARGET_FILE:dpga_nm_bad_fixture>" -P ${_check})
set_tests_properties(target_nm_no_heap_no_float target_nm_detects_violations PROPERTIES LABELS "target;nm" TIMEOUT 60)
