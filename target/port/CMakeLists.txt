# Board ports: cortex-m (bare metal mps2, semihosting) for arm-none-eabi builds, linux otherwise.
# dpga_target_executable(name SOURCES ...) links a program for the current port; tests/target and
# the example firmware use it.
if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  set(DPGA_PORT cortex-m CACHE INTERNAL "board port")
  add_library(dpga_port STATIC cortex-m/startup.cpp)
  target_link_options(dpga_port INTERFACE -T${CMAKE_CURRENT_SOURCE_DIR}/cortex-m/mps2.ld
    -Wl,--gc-sections -Wl,-Map=$<TARGET_PROPERTY:NAME>.map)
else()
  set(DPGA_PORT linux CACHE INTERNAL "board port")
  add_library(dpga_port STATIC linux/port_linux.cpp)
endif()
target_include_directories(dpga_port PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(dpga_port PRIVATE -Wall -Wextra -Werror -fno-exceptions -fno-rtti)

function(dpga_target_executable name)
  cmake_parse_arguments(E "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${E_SOURCES})
  target_link_libraries(${name} PRIVATE dpga_target dpga_port ${E_LIBS})
  target_compile_definitions(${name} PRIVATE DPGA_TARGET=1)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Werror -fno-exceptions -fno-rtti)
  if(DPGA_PORT STREQUAL "cortex-m")
    set_target_properties(${name} PROPERTIES SUFFIX ".elf")
  endif()
endfunction()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/example_firmware.cpp)
  dpga_target_executable(dpga_example_firmware SOURCES example_firmware.cpp)
  target_include_directories(dpga_example_firmware PRIVATE ${DPGA_ROOT}/tests/target)
  # The bundled model: the shipped m7 (models/README.md).
  if(NOT DPGA_FIRMWARE_MODEL)
    set(DPGA_FIRMWARE_MODEL ${DPGA_ROOT}/models/m7_ring.dpga)
  endif()
  target_compile_definitions(dpga_example_firmware PRIVATE DPGA_FIRMWARE_MODEL="${DPGA_FIRMWARE_MODEL}")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/example_firmware.cpp PROPERTIES OBJECT_DEPENDS ${DPGA_FIRMWARE_MODEL})
endif()
# Benchmark: on Cortex-M run with -icount shift=0 so ticks count instructions (docs/target.md).
# It times the shipped m7 (the bundled model of the example firmware unless DPGA_BENCH_MODEL is set).
dpga_target_executable(dpga_bench_firmware SOURCES bench_firmware.cpp)
target_include_directories(dpga_bench_firmware PRIVATE ${DPGA_ROOT}/tests/target)
if(NOT DPGA_BENCH_MODEL)
  set(DPGA_BENCH_MODEL ${DPGA_ROOT}/models/m7_ring.dpga)
endif()
target_compile_definitions(dpga_bench_firmware PRIVATE DPGA_BENCH_MODEL="${DPGA_BENCH_MODEL}")
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/bench_firmware.cpp PROPERTIES OBJECT_DEPENDS ${DPGA_BENCH_MODEL})
