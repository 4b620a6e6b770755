# lvi::slam — the LviSlam facade (lvi/lvi_slam.hpp): synchronisation, the LIO front end, keyframes,
# the pose-graph back end and loop closure on a worker thread, map save/load.
if(NOT TARGET lvi_lio OR NOT TARGET lvi_backend OR NOT TARGET lvi_io)
  message(STATUS "lvi::slam disabled: needs lvi::lio, lvi::backend and lvi::io")
  return()
endif()
find_package(Threads REQUIRED)
lvi_add_library(NAME slam
  SOURCES
    lvi_slam.cpp
    keyframe_cloud.cpp
    odometry_information.cpp
    imu_state_propagator.cpp
  PUBLIC_DEPS lvi::core lvi::lio lvi::backend lvi::io Threads::Threads)
# Geometric loop verification lives in lvi::loop (built when its folder is present).
if(TARGET lvi_loop)
  target_link_libraries(lvi_slam PUBLIC lvi::loop)
  target_compile_definitions(lvi_slam PRIVATE LVI_SLAM_LINK_LOOP=1)
else()
  message(STATUS "lvi::slam: lvi::loop not built: loop candidates will be rejected (no verifier)")
endif()
