file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${_tests})
  get_filename_component(name ${src} NAME_WE)
  dpga_host_gtest(NAME policy_${name} SOURCES ${src} LIBS dpga_policy)
endforeach()
# test_train_cli spawns the real `dpga` binary.
if(TARGET policy_test_train_cli AND TARGET dpga)
  add_dependencies(policy_test_train_cli dpga)
  set_tests_properties(policy_test_train_cli PROPERTIES
    ENVIRONMENT "DPGA_ROOT=${DPGA_ROOT};DPGA_BIN=$<TARGET_FILE:dpga>")
endif()
