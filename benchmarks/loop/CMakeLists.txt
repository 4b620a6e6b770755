if(NOT TARGET lvi::loop_sim)
  return()
endif()
lvi_add_benchmark(NAME bench_loop_query SOURCES bench_loop_query.cpp DEPS lvi::loop lvi::loop_sim)
