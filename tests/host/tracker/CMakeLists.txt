# Host-side checks of the fixed-point tracker against OpenCV (pyrDown / cvtColor bit-exact,
# calcOpticalFlowPyrLK accuracy) on synthetic sequences and, when present, recorded episodes.
find_package(OpenCV REQUIRED COMPONENTS core imgproc video)
dpga_host_gtest(NAME tracker_test_vs_opencv SOURCES test_tracker_vs_opencv.cpp
  LIBS dpga_target ${OpenCV_LIBS} TIMEOUT 300)
target_include_directories(tracker_test_vs_opencv PRIVATE ${OpenCV_INCLUDE_DIRS})

# Recorded episodes: the simulator records them (or the HDF5 reader loads a given dataset).
dpga_host_gtest(NAME tracker_test_episodes SOURCES test_tracker_episodes.cpp
  LIBS dpga_target dpga_data dpga_sim ${OpenCV_LIBS} TIMEOUT 600)
