# The one `dpga` command: one source file per subcommand (cmd_<name>.cpp), each registering
# itself with the registry in command.h. Rooms link their libraries here.
file(GLOB DPGA_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(dpga ${DPGA_CLI_SOURCES})
set(_dpga_cli_libs dpga_util)
foreach(lib dpga_sim dpga_data dpga_nn dpga_diffusion dpga_policy dpga_quant dpga_eval dpga_target)
  if(TARGET ${lib})
    list(APPEND _dpga_cli_libs ${lib})
  endif()
endforeach()
target_link_libraries(dpga PRIVATE ${_dpga_cli_libs})
if(TARGET CLI11::CLI11)
  target_link_libraries(dpga PRIVATE CLI11::CLI11)
endif()
dpga_warnings(dpga)
# The binary lands in build/bin so scripts and tests find it at one place.
set_target_properties(dpga PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
