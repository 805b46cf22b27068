# Closed-loop evaluation: policy interface (float checkpoint / .dpga through the target library),
# rollouts with first-frame correction and on-target tracking, reports.
file(GLOB DPGA_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(dpga_eval STATIC ${DPGA_EVAL_SOURCES})
target_link_libraries(dpga_eval PUBLIC dpga_host_common dpga_util dpga_sim dpga_policy dpga_data dpga_target
                      ${OpenCV_LIBS})
target_include_directories(dpga_eval PRIVATE ${OpenCV_INCLUDE_DIRS})
dpga_warnings(dpga_eval)
