# The quantizer, the .dpga writer/reader and the host integer reference (issue 4, host half).
# Independent of target/: the integer reference is the target's independent check.
file(GLOB DPGA_QUANT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dpga_quant STATIC ${DPGA_QUANT_SOURCES})
dpga_existing_targets(_quant_deps dpga_policy dpga_nn dpga_diffusion dpga_data)
target_link_libraries(dpga_quant PUBLIC dpga_host_common dpga_util dpga_shared ${_quant_deps})
dpga_warnings(dpga_quant)
