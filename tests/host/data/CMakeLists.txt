# One test executable per test_*.cpp file.
dpga_existing_targets(_libs dpga_sim dpga_data)
file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${_tests})
  get_filename_component(name ${src} NAME_WE)
  dpga_host_gtest(NAME data_${name} SOURCES ${src} LIBS ${_libs})
endforeach()
