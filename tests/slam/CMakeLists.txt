# The LviSlam facade's tests (label `slam`); the threading test also carries `threads` so that the
# ThreadSanitizer stage can pick it alone.
if(NOT TARGET lvi::slam OR NOT TARGET lvi::sim OR NOT TARGET lvi::eval)
  return()
endif()
lvi_add_test(NAME test_slam_facade SOURCES test_slam_facade.cpp
  DEPS lvi::slam lvi::sim lvi::eval LABELS slam)
if(TARGET lvi::loop)
  lvi_add_test(NAME test_slam_map SOURCES test_slam_map.cpp
    DEPS lvi::slam lvi::loop lvi::sim lvi::eval LABELS slam)
  lvi_add_test(NAME test_slam_threads SOURCES test_slam_threads.cpp
    DEPS lvi::slam lvi::loop lvi::sim lvi::eval LABELS slam threads)
endif()
# Resource bounds (issue #10): keyframe clouds held in memory, pose-graph keyframes (with loops).
if(TARGET lvi::loop)
  lvi_add_test(NAME test_slam_memory SOURCES test_slam_memory.cpp
    DEPS lvi::slam lvi::loop lvi::sim lvi::eval lvi::io LABELS slam)
endif()
# Loop consistency in the facade (issue #7): injected false loops are held back.
if(TARGET lvi::loop)
  lvi_add_test(NAME test_slam_consistency SOURCES test_slam_consistency.cpp
    DEPS lvi::slam lvi::loop lvi::sim lvi::eval LABELS slam)
endif()
