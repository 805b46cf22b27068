# Host tools: Eigen float trainer, ODE simulation, data/annotation, quantizer, evaluation, CLI.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs highgui video videoio)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG QUIET)
find_package(OpenMP REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)

# Every host library sees host/ as include root: #include "sim/ur5e.h".
add_library(dpga_host_common INTERFACE)
target_include_directories(dpga_host_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dpga_host_common INTERFACE Eigen3::Eigen nlohmann_json::nlohmann_json
  OpenMP::OpenMP_CXX Threads::Threads dpga_shared)
target_compile_options(dpga_host_common INTERFACE -O2)

# Order matters only for readability; each room's CMakeLists names its dependencies.
dpga_add_subdirs(util nn sim data diffusion policy quant eval cli)
