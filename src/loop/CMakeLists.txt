# lvi::loop: loop closure — the LoopDetector interface, the distance-based and Scan Context-style
# detectors, LOAM features (Eq. 9–10), geometric verification (Eq. 11 / Eq. 1), PR evaluation.
# Needs lvi::lidar (voxel map, plane fits) for verification.
if(NOT TARGET lvi::lidar)
  message(STATUS "lvi::loop disabled: lvi::lidar is not built")
  return()
endif()
set(lvi_loop_sources
  distance_detector.cpp
  scan_context.cpp
  scan_context_detector.cpp
  loam_features.cpp
  verification.cpp
  detector_factory.cpp
  loop_evaluation.cpp
  loop_consistency.cpp
  # lcnet: add lcnet_detector.cpp (and its OpenCV dnn dependency below) here.
)
lvi_add_library(NAME loop SOURCES ${lvi_loop_sources}
  PUBLIC_DEPS lvi::core lvi::lidar lvi::io)
if(LVI_HAVE_NANOFLANN)
  # Header-only: its include path only, so the exported (static) lvi::loop does not name the
  # nanoflann target that installed consumers would then have to find.
  target_include_directories(lvi_loop PRIVATE
    $<BUILD_INTERFACE:$<TARGET_PROPERTY:nanoflann::nanoflann,INTERFACE_INCLUDE_DIRECTORIES>>)
  target_compile_definitions(lvi_loop PRIVATE LVI_LOOP_HAVE_NANOFLANN=1)
endif()
# lcnet: target_compile_definitions(lvi_loop PRIVATE LVI_LOOP_HAVE_LCNET=1) once it is built.

# lvi::loop_sim: keyframes with ground truth from the simulator (evaluation and tests).
if(TARGET lvi::sim OR EXISTS ${PROJECT_SOURCE_DIR}/src/sim/CMakeLists.txt)
  lvi_add_library(NAME loop_sim SOURCES sim_keyframes.cpp PUBLIC_DEPS lvi::loop lvi::sim)
endif()
# Unity build (LVI_UNITY_BUILD, cmake/LviHelpers.cmake): same file-local names as
# scan_context_detector.cpp (kMagic, kVersion), so it is compiled on its own.
set_source_files_properties(distance_detector.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
