if(NOT TARGET lvi::lio OR NOT TARGET lvi::sim OR NOT TARGET lvi::eval)
  return()
endif()
# End-to-end runner (a plain executable: one scenario per run, see docs/lio.md).
add_executable(bench_lio_sequences bench_lio_sequences.cpp)
target_link_libraries(bench_lio_sequences PRIVATE lvi::lio lvi::sim lvi::eval)
lvi_set_warnings(bench_lio_sequences PRIVATE)
# Sweep-level Google Benchmark (addLidar and its hot stages on campus sweeps).
lvi_add_benchmark(NAME bench_lio_sweep SOURCES bench_lio_sweep.cpp DEPS lvi::lio lvi::sim)
# Memory over a long run (VmRSS/VmHWM and map size every N sweeps, docs/lio.md).
add_executable(bench_lio_memory bench_lio_memory.cpp)
target_link_libraries(bench_lio_memory PRIVATE lvi::lio lvi::sim)
lvi_set_warnings(bench_lio_memory PRIVATE)
