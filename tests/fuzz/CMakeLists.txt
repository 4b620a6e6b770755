# libFuzzer targets for every parser (issue #10). Built only with -DLVI_BUILD_FUZZERS=ON and a
# clang compiler; scripts/fuzz.sh configures such a build (clang++-14, ASan + UBSan) and runs each
# target for a bounded time on its corpus under corpus/<name>/.
option(LVI_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
if(NOT LVI_BUILD_FUZZERS)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(STATUS "lvi fuzzers skipped: LVI_BUILD_FUZZERS needs clang (CMAKE_CXX_COMPILER=clang++-14), "
                 "this build uses ${CMAKE_CXX_COMPILER_ID}")
  return()
endif()

# The whole folder is compiled with -fsanitize=address,undefined (scripts/fuzz.sh passes it in
# CMAKE_CXX_FLAGS). Coverage for the fuzzer goes only on the code being fuzzed: the harnesses
# (with the parser sources they compile in) link libFuzzer, and lvi::io, the library that holds
# the dataset, cloud and map-file parsers, gets -fsanitize=fuzzer-no-link. The rest of the
# libraries stay uninstrumented for coverage, so the unit tests that scripts/ci.sh builds in
# the same folder do not pay for it (docs/reliability.md, "Sanitizer flags").
target_compile_options(lvi_io PRIVATE -fsanitize=fuzzer-no-link)
function(lvi_add_fuzzer name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_DEPS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize=object-size
                         -fno-sanitize-recover=undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_property(GLOBAL APPEND PROPERTY LVI_FUZZERS ${name})
endfunction()

foreach(f kitti_bin kitti_calib kitti_times kitti_poses tum_trajectory kitti_raw_oxts
          kitti_raw_timestamps mulran_bin mulran_csv euroc_csv euroc_yaml ply pcd map_file)
  lvi_add_fuzzer(fuzz_${f} SOURCES fuzz_${f}.cpp DEPS lvi::io)
endforeach()
if(TARGET lvi::backend)
  # graph_io.cpp alone (no Ceres code is needed to parse), so the fuzz build does not compile
  # the whole back end.
  lvi_add_fuzzer(fuzz_pose_graph SOURCES fuzz_pose_graph.cpp ${PROJECT_SOURCE_DIR}/src/backend/graph_io.cpp
                 DEPS lvi::core)
endif()
# The examples' YAML run configuration (examples/common/run_config.cpp, compiled in here alone).
set(lvi_run_config_src ${PROJECT_SOURCE_DIR}/examples/common/run_config.cpp)
if(EXISTS ${lvi_run_config_src} AND TARGET lvi::lio AND TARGET yaml-cpp)
  lvi_add_fuzzer(fuzz_run_config SOURCES fuzz_run_config.cpp ${lvi_run_config_src} DEPS lvi::lio yaml-cpp)
  target_include_directories(fuzz_run_config PRIVATE ${PROJECT_SOURCE_DIR}/examples/common/include)
endif()

get_property(lvi_fuzzers GLOBAL PROPERTY LVI_FUZZERS)
add_custom_target(lvi_fuzzers DEPENDS ${lvi_fuzzers})
