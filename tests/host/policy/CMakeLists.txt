file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${_tests})
  get_filename_component(name ${src} NAME_WE)
  dpga_host_gtest(NAME policy_${name} SOURCES ${src} LIBS dpga_policy)
endforeach()
# Trainer tests: passive OpenMP waiting, since spinning threads on a loaded 2-core machine make
# these small steps ~50x slower; test_train_cli spawns the real `dpga` binary.
foreach(t policy_test_trainer policy_test_float_policy)
  if(TARGET ${t})
    set_tests_properties(${t} PROPERTIES ENVIRONMENT "DPGA_ROOT=${DPGA_ROOT};OMP_WAIT_POLICY=passive")
  endif()
endforeach()
if(TARGET policy_test_train_cli AND TARGET dpga)
  add_dependencies(policy_test_train_cli dpga)
  set_tests_properties(policy_test_train_cli PROPERTIES
    ENVIRONMENT "DPGA_ROOT=${DPGA_ROOT};OMP_WAIT_POLICY=passive;DPGA_BIN=$<TARGET_FILE:dpga>")
endif()
