# Reliability (issue #10): the map file's crash safety and corruption checks, determinism, fault
# injection. Label `reliability`.
lvi_add_test(NAME test_map_file SOURCES test_map_file.cpp DEPS lvi::io LABELS reliability)
# The fuzz seed map files are written by an independent (Python/zlib) implementation of the format.
target_compile_definitions(test_map_file PRIVATE LVI_FUZZ_CORPUS_DIR="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus")
if(TARGET lvi::lio AND TARGET lvi::sim)
  lvi_add_test(NAME test_determinism SOURCES test_determinism.cpp DEPS lvi::lio lvi::sim LABELS reliability)
endif()
# Fault injection through the LviSlam facade on a cheap `parking` recording (issue #10, table in
# docs/reliability.md): one test per fault, ~1-3 s each.
if(TARGET lvi::slam AND TARGET lvi::sim AND TARGET lvi::eval)
  lvi_add_test(NAME test_fault_injection SOURCES test_fault_injection.cpp DEPS lvi::slam lvi::sim lvi::eval
               LABELS reliability)
  # Memory over an hour of simulated driving (not a ctest: it runs for many minutes).
  add_executable(memory_soak memory_soak.cpp)
  target_link_libraries(memory_soak PRIVATE lvi::slam lvi::sim)
  lvi_set_warnings(memory_soak PRIVATE)
endif()
