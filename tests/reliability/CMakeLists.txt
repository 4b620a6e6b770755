# Reliability (issue #10): the map file's crash safety and corruption checks, determinism, fault
# injection. Label `reliability`.
lvi_add_test(NAME test_map_file SOURCES test_map_file.cpp DEPS lvi::io LABELS reliability)
# The fuzz seed map files are written by an independent (Python/zlib) implementation of the format.
target_compile_definitions(test_map_file PRIVATE LVI_FUZZ_CORPUS_DIR="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus")
if(TARGET lvi::lio AND TARGET lvi::sim)
  lvi_add_test(NAME test_determinism SOURCES test_determinism.cpp DEPS lvi::lio lvi::sim LABELS reliability)
endif()
# Work in progress (not built by default): the error-after-recovery measure is wrong (11.6 m on the
# fault-free run, alignment taken from the first 6 s only) and a case takes ~150 s on the loaded
# build machine. -DLVI_BUILD_FAULT_INJECTION=ON builds it.
option(LVI_BUILD_FAULT_INJECTION "Build the unfinished fault-injection suite" OFF)
if(LVI_BUILD_FAULT_INJECTION AND TARGET lvi::lio AND TARGET lvi::sim AND TARGET lvi::eval)
  lvi_add_test(NAME test_fault_injection SOURCES test_fault_injection.cpp DEPS lvi::lio lvi::sim lvi::eval
               LABELS reliability)
endif()
