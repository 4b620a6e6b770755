# lvi::eval: trajectory evaluation (ATE with Umeyama alignment, RPE, KITTI devkit segment errors),
# checked against evo and kitti-odom-eval in docs/evaluation.md.
# lvi::io is always built (it has no optional hard dependency); src/io is configured after this
# folder (alphabetical order), which is fine: link items are resolved at generate time.
lvi_add_library(NAME eval
  SOURCES error_statistics.cpp umeyama.cpp association.cpp ate.cpp rpe.cpp kitti_metrics.cpp
  PUBLIC_DEPS lvi::core lvi::io)
# Unity build (LVI_UNITY_BUILD, cmake/LviHelpers.cmake): these define the same file-local constant
# as ate.cpp (kRadToDeg), so each is compiled on its own.
set_source_files_properties(rpe.cpp kitti_metrics.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
