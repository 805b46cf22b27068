# Simulation: UR5e in ODE, gripper, tasks, scripted expert, cameras, software renderer.
file(GLOB DPGA_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT DPGA_SIM_SOURCES)
  return()
endif()
# The renderer's pixels must not depend on FMA contraction (byte-identical images everywhere).
file(GLOB _render_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/render*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/mesh*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/texture*.cpp)
set_source_files_properties(${_render_sources} PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
add_library(dpga_sim STATIC ${DPGA_SIM_SOURCES})
target_link_libraries(dpga_sim PUBLIC dpga_host_common dpga_util PkgConfig::ODE)
dpga_warnings(dpga_sim)
