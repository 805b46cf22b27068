# Tests mirror the source tree: tests/host/<room>/ for host rooms, tests/target/ for the target
# library (built natively and with every cross toolchain; cross runs go through the emulator the
# toolchain file sets as CMAKE_CROSSCOMPILING_EMULATOR).
if(DPGA_BUILD_HOST)
  find_package(GTest REQUIRED)
  add_subdirectory(host)
  # scripts/experiments/common.sh's guards (bash only: no build needed)
  add_test(NAME scripts_test_experiments_common COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_experiments_common.sh)
  set_tests_properties(scripts_test_experiments_common PROPERTIES LABELS host TIMEOUT 60)
  # scripts/experiments' Python checks (same_rollouts.py, bound_under_null.py) on hand-made inputs
  add_test(NAME scripts_test_experiments_python COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_experiments_python.sh)
  set_tests_properties(scripts_test_experiments_python PROPERTIES LABELS host TIMEOUT 60)
endif()
dpga_add_subdirs(target shared)
