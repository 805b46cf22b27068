# One test executable per test_*.cpp file. The data room needs only dpga_data (sim/camera.h is
# header-only), so these tests build even while the simulation is mid-edit.
file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
if(NOT TARGET dpga_data)
  return()
endif()
foreach(src ${_tests})
  get_filename_component(name ${src} NAME_WE)
  dpga_host_gtest(NAME data_${name} SOURCES ${src} LIBS dpga_data)
endforeach()
