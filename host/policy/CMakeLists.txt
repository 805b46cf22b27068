# Policies: config, AttnEnc, DP-GA and baselines, trainer, float policy object.
file(GLOB DPGA_POLICY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dpga_policy STATIC ${DPGA_POLICY_SOURCES})
dpga_existing_targets(_policy_deps dpga_nn dpga_diffusion dpga_data)
target_link_libraries(dpga_policy PUBLIC dpga_host_common dpga_util dpga_shared ${_policy_deps})
dpga_warnings(dpga_policy)
