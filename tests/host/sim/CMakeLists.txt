# One test executable per test_*.cpp file.
file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${_tests})
  get_filename_component(name ${src} NAME_WE)
  dpga_host_gtest(NAME sim_${name} SOURCES ${src} LIBS dpga_sim dpga_sim dpga_data)
endforeach()
