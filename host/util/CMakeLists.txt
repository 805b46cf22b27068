add_library(dpga_util STATIC error.cpp atomic_file.cpp progress.cpp)
target_link_libraries(dpga_util PUBLIC dpga_host_common)
dpga_warnings(dpga_util)
