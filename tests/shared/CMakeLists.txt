# Host-side (gtest) tests of the header-only shared/ code; the same headers are exercised on every
# target by tests/target/test_shared.cpp.
if(NOT DPGA_BUILD_HOST)
  return()
endif()
add_executable(gen_gaussian_table gen_gaussian_table.cpp)
foreach(name fixed_point gaussian)
  dpga_host_gtest(NAME shared_test_${name} SOURCES test_${name}.cpp LIBS dpga_shared TIMEOUT 120)
  target_include_directories(shared_test_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${DPGA_ROOT}/tests/target)
endforeach()
