# Data: HDF5 datasets, keypoint annotation (oracle / interactive), LK tracking, videos.
file(GLOB DPGA_DATA_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT DPGA_DATA_SOURCES)
  return()
endif()
add_library(dpga_data STATIC ${DPGA_DATA_SOURCES})
target_include_directories(dpga_data PUBLIC ${OpenCV_INCLUDE_DIRS} ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(dpga_data PUBLIC dpga_host_common dpga_util ${OpenCV_LIBS} ${HDF5_C_LIBRARIES})
dpga_warnings(dpga_data)
