# Helper functions shared by every module's CMakeLists.txt.
#
#   lvi_add_library(NAME <area> [HEADER_ONLY] SOURCES ... PUBLIC_DEPS ... PRIVATE_DEPS ...)
#     creates target lvi_<area> with alias lvi::<area>, exported and installed as lvi::<area>.
#   lvi_add_test(NAME <exe> SOURCES ... DEPS ... [LABELS ...])
#     a GoogleTest executable linked with GTest::gtest_main, its tests discovered by CTest.
#   lvi_add_benchmark(NAME <exe> SOURCES ... DEPS ...)
#   lvi_add_example(NAME <exe> SOURCES ... DEPS ...)   (installed to bin/)

include(CMakeParseArguments)

# Warnings as errors on our own targets only (never on consumers).
function(lvi_set_warnings target scope)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} ${scope}
      $<BUILD_INTERFACE:-Wall -Wextra -Wpedantic $<$<BOOL:${LVI_WERROR}>:-Werror>>)
  endif()
endfunction()

# Unity ("jumbo") builds of the libraries: a library's .cpp files are compiled LVI_UNITY_BATCH_SIZE
# at a time as one translation unit, so the Eigen/Ceres/STL headers they share are parsed and
# their templates instantiated once per batch (docs/build.md, "Build time"). Test, benchmark and
# example targets are left alone (one source each: nothing to merge, and ccache keys stay per file).
# A source that must stay alone: set_source_files_properties(x.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON).
# Off by default (session 5): measured -37 % CPU on lvi_imu+lvi_io+lvi_eval, but the other
# libraries' unity batches have not been through a -Werror build and ctest yet.
option(LVI_UNITY_BUILD "Compile each library's sources in unity batches (faster cold builds)" OFF)
set(LVI_UNITY_BATCH_SIZE 8 CACHE STRING "Source files per unity translation unit (LVI_UNITY_BUILD)")
function(lvi_set_unity target)
  if(LVI_UNITY_BUILD)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON
      UNITY_BUILD_MODE BATCH UNITY_BUILD_BATCH_SIZE ${LVI_UNITY_BATCH_SIZE})
  endif()
endfunction()

set_property(GLOBAL PROPERTY LVI_EXPORTED_TARGETS "")

function(lvi_add_library)
  cmake_parse_arguments(A "HEADER_ONLY" "NAME" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(tgt lvi_${A_NAME})
  if(A_HEADER_ONLY)
    add_library(${tgt} INTERFACE)
    target_include_directories(${tgt} INTERFACE
      $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(${tgt} INTERFACE ${A_PUBLIC_DEPS})
    target_compile_features(${tgt} INTERFACE cxx_std_17)
  else()
    add_library(${tgt} ${A_SOURCES})
    target_include_directories(${tgt} PUBLIC
      $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(${tgt} PUBLIC ${A_PUBLIC_DEPS} PRIVATE ${A_PRIVATE_DEPS})
    target_compile_features(${tgt} PUBLIC cxx_std_17)
    set_target_properties(${tgt} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    lvi_set_warnings(${tgt} PRIVATE)
    lvi_set_unity(${tgt})
  endif()
  set_target_properties(${tgt} PROPERTIES EXPORT_NAME ${A_NAME})
  add_library(lvi::${A_NAME} ALIAS ${tgt})
  install(TARGETS ${tgt} EXPORT lvi_slamTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  set_property(GLOBAL APPEND PROPERTY LVI_EXPORTED_TARGETS ${tgt})
endfunction()

function(lvi_add_test)
  cmake_parse_arguments(A "" "NAME;TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${A_NAME} ${A_SOURCES})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS} lvi_test_common GTest::gtest_main)
  lvi_set_warnings(${A_NAME} PRIVATE)
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 600)
  endif()
  gtest_discover_tests(${A_NAME}
    DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT ${A_TIMEOUT} LABELS "${A_LABELS}")
endfunction()

function(lvi_add_benchmark)
  cmake_parse_arguments(A "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${A_NAME} ${A_SOURCES})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS} benchmark::benchmark)
  lvi_set_warnings(${A_NAME} PRIVATE)
  set_property(GLOBAL APPEND PROPERTY LVI_BENCHMARKS ${A_NAME})
endfunction()

function(lvi_add_example)
  cmake_parse_arguments(A "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${A_NAME} ${A_SOURCES})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS})
  lvi_set_warnings(${A_NAME} PRIVATE)
  install(TARGETS ${A_NAME} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

# add_subdirectory() for every immediate subfolder of `dir` that holds a CMakeLists.txt, in a
# fixed order (so modules can be added without editing a central list).
function(lvi_add_subdirectories dir)
  file(GLOB children LIST_DIRECTORIES true RELATIVE ${dir} ${dir}/*)
  list(SORT children)
  foreach(child ${children})
    if(IS_DIRECTORY ${dir}/${child} AND EXISTS ${dir}/${child}/CMakeLists.txt)
      add_subdirectory(${dir}/${child})
    endif()
  endforeach()
endfunction()
