# lvi::lio — the LiDAR-inertial odometry pipeline (and LiDAR-only mode) composed from lvi::imu,
# lvi::filter and lvi::lidar. Eigen only (through its dependencies).
if(NOT TARGET lvi_lidar AND NOT LVI_HAVE_ROBIN_MAP)
  message(STATUS "lvi::lio disabled: lvi::lidar is not built")
  return()
endif()
lvi_add_library(NAME lio SOURCES lio_odometry.cpp lio_visual.cpp
  PUBLIC_DEPS lvi::core lvi::filter lvi::imu lvi::lidar lvi::vision)
