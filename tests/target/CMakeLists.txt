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

# The example firmware is a test too: it must run to the end and print its hash line.
if(TARGET dpga_example_firmware)
  add_test(NAME target_example_firmware COMMAND dpga_example_firmware WORKING_DIRECTORY ${DPGA_ROOT})
  set_tests_properties(target_example_firmware PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77
    LABELS "target" PASS_REGULAR_EXPRESSION "firmware hash 0x[0-9a-f]+ ok")
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/nm/CMakeLists.txt)
  add_subdirectory(nm)
endif()
