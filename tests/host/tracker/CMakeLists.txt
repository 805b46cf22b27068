# Host-side checks of the fixed-point tracker against OpenCV (pyrDown / cvtColor bit-exact,
# calcOpticalFlowPyrLK accuracy) on synthetic sequences and, when present, recorded episodes.
find_package(OpenCV REQUIRED COMPONENTS core imgproc video)
dpga_host_gtest(NAME tracker_test_vs_opencv SOURCES test_tracker_vs_opencv.cpp
  LIBS dpga_target ${OpenCV_LIBS} TIMEOUT 300)
target_include_directories(tracker_test_vs_opencv PRIVATE ${OpenCV_INCLUDE_DIRS})

# Recorded episodes need the data room's HDF5 reader.
if(TARGET dpga_data)
  dpga_host_gtest(NAME tracker_test_episodes SOURCES test_tracker_episodes.cpp
    LIBS dpga_target dpga_data ${OpenCV_LIBS} TIMEOUT 600)
  # Without a recorded dataset the test skips; make ctest say so instead of "Passed".
  set_tests_properties(tracker_test_episodes PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
