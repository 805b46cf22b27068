# Diffusion: noise schedules, DDPM training noise, DDPM / DDIM samplers (float, host).
add_library(dpga_diffusion STATIC schedule.cpp)
target_link_libraries(dpga_diffusion PUBLIC dpga_host_common dpga_util)
dpga_warnings(dpga_diffusion)
