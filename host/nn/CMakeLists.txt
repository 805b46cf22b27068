# host/nn: float/double layer library with explicit forward/backward (see layer.h for the contract).
file(GLOB DPGA_NN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dpga_nn STATIC ${DPGA_NN_SOURCES})
target_link_libraries(dpga_nn PUBLIC dpga_host_common dpga_util)
# Measured (docs/nn.md): -O3 -march=native makes the conv GEMMs use AVX-512 and more than
# doubles backbone throughput. Private flags: only this library's objects are built with them.
option(DPGA_NN_NATIVE "Build host/nn with -march=native" ON)
target_compile_options(dpga_nn PRIVATE -O3)
if(DPGA_NN_NATIVE)
  target_compile_options(dpga_nn PRIVATE -march=native)
endif()
dpga_warnings(dpga_nn)
# GCC 12's avx512fintrin.h trips -Wmaybe-uninitialized inside Eigen's kernels (a known false positive).
set_source_files_properties(gemm.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized;-Wno-uninitialized")
