# One test executable per test_*.cpp file (gradient checks run in double on tiny shapes).
file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${_tests})
  get_filename_component(name ${src} NAME_WE)
  dpga_host_gtest(NAME nn_${name} SOURCES ${src} LIBS dpga_nn LABELS nn TIMEOUT 300)
  target_include_directories(nn_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  dpga_warnings(nn_${name})
endforeach()
