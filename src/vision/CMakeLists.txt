# lvi::vision: image pyramids, the photometric residual, the visual map, the camera update of the
# iterated filter and two-view direct alignment (docs/vision.md). Eigen only (no OpenCV in its
# headers or sources: images are lvi::GrayImage; lvi::io reads files).
lvi_add_library(NAME vision
  SOURCES image_pyramid.cpp photometric_system.cpp visual_map.cpp visual_tracker.cpp
          direct_align.cpp stereo_depth.cpp stereo_rectify.cpp stereo_points.cpp
  PUBLIC_DEPS lvi::core lvi::filter)
