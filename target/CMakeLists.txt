# The fixed-point, static-memory target library. Builds for the host and for every toolchain.
file(GLOB_RECURSE DPGA_TARGET_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(DPGA_TARGET_SOURCES)
  add_library(dpga_target STATIC ${DPGA_TARGET_SOURCES})
else()
  add_library(dpga_target INTERFACE)
endif()
get_target_property(_type dpga_target TYPE)
if(_type STREQUAL "INTERFACE_LIBRARY")
  target_include_directories(dpga_target INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(dpga_target INTERFACE dpga_shared)
else()
  target_include_directories(dpga_target PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(dpga_target PUBLIC dpga_shared)
  target_compile_options(dpga_target PRIVATE -Wall -Wextra -Werror -fno-exceptions -fno-rtti)
  # DPGA_TARGET keeps host-only (double) helpers out; -fstack-usage gives the worst-stack figure.
  target_compile_definitions(dpga_target PRIVATE DPGA_TARGET=1)
  if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
    target_compile_options(dpga_target PRIVATE -fstack-usage)
    # Flash: the blob loader / validator and the status names run once per model_init, not per
    # step, so on the board they are built for size (docs/target.md §4).
    set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/model.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/status.cpp
                                ${CMAKE_CURRENT_SOURCE_DIR}/src/unet1d.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/global_encoder.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/markers.cpp
                                PROPERTIES COMPILE_OPTIONS -Os)
  endif()
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/port/CMakeLists.txt)
  add_subdirectory(port)
endif()
