# lvi::backend: the SE(3) pose-graph back end on Ceres (with SuiteSparse where Ceres has it).
if(NOT LVI_HAVE_CERES)
  message(STATUS "lvi::backend disabled: Ceres 2.1 not found")
  return()
endif()

lvi_add_library(NAME backend
  SOURCES
    se3_manifold.cpp
    factors.cpp
    robust_loss.cpp
    chordal_initialization.cpp
    pose_graph.cpp
    graph_io.cpp
    graph_metrics.cpp
    optimality_certificate.cpp
  PUBLIC_DEPS lvi::core lvi::imu Ceres::ceres)

# CHOLMOD directly (Ceres links it): the fill-reducing ordering of PoseGraphOptions.
if(TARGET SuiteSparse::CHOLMOD)
  target_link_libraries(lvi_backend PRIVATE SuiteSparse::CHOLMOD)
  target_compile_definitions(lvi_backend PRIVATE LVI_HAVE_CHOLMOD=1)
endif()
