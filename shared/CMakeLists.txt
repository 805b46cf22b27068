# Header-only code used by host and target alike: model file format, fixed-point primitives,
# PRNG + integer Gaussian, DDIM table layout. Dependency-free (stdint/stddef/string.h only).
add_library(dpga_shared INTERFACE)
target_include_directories(dpga_shared INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
