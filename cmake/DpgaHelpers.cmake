# Small helpers shared by every room's CMakeLists.txt.

# dpga_add_subdirs(a b c): add each listed subdirectory that has a CMakeLists.txt, so a room
# appears in the build as soon as it exists.
function(dpga_add_subdirs)
  foreach(d ${ARGN})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
      add_subdirectory(${d})
    endif()
  endforeach()
endfunction()

# dpga_host_gtest(NAME name SOURCES ... LIBS ... [LABELS ...] [TIMEOUT s])
# One GoogleTest executable registered with ctest; run from the repository root so tests can
# read models/ and tests/golden/ by relative path.
function(dpga_host_gtest)
  cmake_parse_arguments(T "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  add_test(NAME ${T_NAME} COMMAND ${T_NAME} WORKING_DIRECTORY ${DPGA_ROOT})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  set_tests_properties(${T_NAME} PROPERTIES TIMEOUT ${T_TIMEOUT} LABELS "host;${T_LABELS}"
    ENVIRONMENT "DPGA_ROOT=${DPGA_ROOT}")
endfunction()

# dpga_warnings(target): the warning set every room builds with.
function(dpga_warnings tgt)
  target_compile_options(${tgt} PRIVATE -Wall -Wextra)
endfunction()

# dpga_existing_targets(OUT a b c): the subset of the named targets that exist.
function(dpga_existing_targets out)
  set(res)
  foreach(t ${ARGN})
    if(TARGET ${t})
      list(APPEND res ${t})
    endif()
  endforeach()
  set(${out} ${res} PARENT_SCOPE)
endfunction()
