add_library(dpga_util STATIC error.cpp atomic_file.cpp progress.cpp plot.cpp)
target_link_libraries(dpga_util PUBLIC dpga_host_common ${OpenCV_LIBS})
target_include_directories(dpga_util PUBLIC ${OpenCV_INCLUDE_DIRS})
dpga_warnings(dpga_util)
