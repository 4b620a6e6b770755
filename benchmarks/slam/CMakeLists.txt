# End-to-end cost of the LviSlam facade on a short simulator run.
if(NOT TARGET lvi::slam OR NOT TARGET lvi::sim)
  return()
endif()
lvi_add_benchmark(NAME bench_slam_end_to_end SOURCES bench_slam_end_to_end.cpp DEPS lvi::slam lvi::sim)
