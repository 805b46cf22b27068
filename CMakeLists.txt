cmake_minimum_required(VERSION 3.20)
project(dpga VERSION 0.1.0 LANGUAGES C CXX)

# One build for the whole product. The host tools (simulation, trainer, quantizer, CLI) need
# Eigen/OpenCV/ODE/HDF5; the target library and its tests build anywhere, including the
# cross toolchains in toolchains/ (configure those with -DDPGA_BUILD_HOST=OFF).
option(DPGA_BUILD_HOST  "Build the host tools (needs Eigen, OpenCV, ODE, HDF5)" ON)
option(DPGA_BUILD_TESTS "Build the tests (ctest runs them; cross builds run under QEMU)" ON)
option(DPGA_SANITIZE    "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(DpgaHelpers)

if(DPGA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

set(DPGA_ROOT ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(shared)
add_subdirectory(target)
if(DPGA_BUILD_HOST)
  add_subdirectory(host)
endif()
if(DPGA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
