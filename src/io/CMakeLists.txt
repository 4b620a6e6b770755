# lvi::io: dataset readers and writers (KITTI odometry, KITTI raw, MulRan, EuRoC), trajectories,
# PLY/PCD clouds. PNG images through OpenCV's imgcodecs when OpenCV is found; without it the
# library builds without image support (image_io.cpp returns Unsupported, image streams skipped).
set(lvi_io_sources
  sensor_rig.cpp
  sensor_event.cpp
  trajectory_io.cpp
  ply.cpp
  pcd.cpp
  image_io.cpp
  dataset_source.cpp
  kitti.cpp
  kitti_raw.cpp
  mulran.cpp
  euroc.cpp
  euroc_yaml.cpp
  map_file.cpp
)
if(LVI_HAVE_OPENCV)
  lvi_add_library(NAME io SOURCES ${lvi_io_sources}
    PUBLIC_DEPS lvi::core
    PRIVATE_DEPS opencv_core opencv_imgcodecs opencv_imgproc)
  target_compile_definitions(lvi_io PRIVATE LVI_IO_WITH_OPENCV=1)
else()
  message(STATUS "lvi::io: OpenCV not found, building WITHOUT image (PNG) support")
  lvi_add_library(NAME io SOURCES ${lvi_io_sources} PUBLIC_DEPS lvi::core)
endif()
# Unity build (LVI_UNITY_BUILD, cmake/LviHelpers.cmake): same file-local helper as kitti_raw.cpp
# (rotZYX), so it is compiled on its own.
set_source_files_properties(mulran.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
