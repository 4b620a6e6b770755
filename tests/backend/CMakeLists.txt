if(NOT TARGET lvi::backend)
  return()
endif()

lvi_add_test(NAME test_backend_manifold SOURCES test_backend_manifold.cpp
  DEPS lvi::backend GTest::gmock)
lvi_add_test(NAME test_backend_factors SOURCES test_backend_factors.cpp DEPS lvi::backend)
lvi_add_test(NAME test_backend_pose_graph SOURCES test_backend_pose_graph.cpp DEPS lvi::backend)
lvi_add_test(NAME test_backend_robust SOURCES test_backend_robust.cpp DEPS lvi::backend)
lvi_add_test(NAME test_backend_graph_io SOURCES test_backend_graph_io.cpp DEPS lvi::backend)
# The IMU factor wrapper needs lvi::imu (Eigen only; always built when present in the tree).
if(TARGET lvi::imu)
  lvi_add_test(NAME test_backend_imu_cost SOURCES test_backend_imu_cost.cpp DEPS lvi::backend lvi::imu)
endif()
lvi_add_test(NAME test_backend_imu_graph SOURCES test_backend_imu_graph.cpp DEPS lvi::backend)
lvi_add_test(NAME test_backend_certificate SOURCES test_backend_certificate.cpp DEPS lvi::backend)
