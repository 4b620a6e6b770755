cmake_minimum_required(VERSION 3.16)
# C is enabled as well as C++: PCL's VTK config needs it to find MPI (see docs/build.md).
project(lvi_slam VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Tightly coupled LiDAR-inertial-visual SLAM with loop closure")

# Release when no build type is given; a user's choice is never overridden.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  set_property(CACHE CMAKE_BUILD_TYPE PROPERTY STRINGS Debug Release RelWithDebInfo MinSizeRel)
endif()

if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(LVI_IS_TOP_LEVEL ON)
else()
  set(LVI_IS_TOP_LEVEL OFF)
endif()

option(LVI_BUILD_TESTS "Build the unit tests" ${LVI_IS_TOP_LEVEL})
option(LVI_BUILD_BENCHMARKS "Build the Google Benchmark kernels" ${LVI_IS_TOP_LEVEL})
option(LVI_BUILD_EXAMPLES "Build the example binaries" ${LVI_IS_TOP_LEVEL})
option(LVI_WERROR "Treat warnings in lvi_slam's own targets as errors" ${LVI_IS_TOP_LEVEL})
set(LVI_SANITIZE "" CACHE STRING "Sanitizer build: '', 'address' (ASan+UBSan) or 'thread'")

if(NOT CMAKE_CXX_STANDARD)
  set(CMAKE_CXX_STANDARD 17)
endif()
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(LviHelpers)
include(LviDependencies)
include(LviSanitizers)

# Library modules: one folder per area under src/ (core is header-only, in include/lvi/core).
lvi_add_subdirectories(${PROJECT_SOURCE_DIR}/src)

# The umbrella target: everything that was built.
add_library(lvi_lvi_slam INTERFACE)
get_property(lvi_modules GLOBAL PROPERTY LVI_EXPORTED_TARGETS)
target_link_libraries(lvi_lvi_slam INTERFACE ${lvi_modules})
set_target_properties(lvi_lvi_slam PROPERTIES EXPORT_NAME lvi_slam)
add_library(lvi::lvi_slam ALIAS lvi_lvi_slam)
install(TARGETS lvi_lvi_slam EXPORT lvi_slamTargets)

install(DIRECTORY include/lvi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/lvi_slam)

set(LVI_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/lvi_slam)
install(EXPORT lvi_slamTargets NAMESPACE lvi:: DESTINATION ${LVI_CMAKE_DIR})
configure_package_config_file(cmake/lvi_slamConfig.cmake.in
  ${PROJECT_BINARY_DIR}/lvi_slamConfig.cmake INSTALL_DESTINATION ${LVI_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/lvi_slamConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/lvi_slamConfig.cmake
              ${PROJECT_BINARY_DIR}/lvi_slamConfigVersion.cmake
        DESTINATION ${LVI_CMAKE_DIR})

if(LVI_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LVI_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(LVI_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
# Python bindings (option LVI_BUILD_PYTHON, default ON when Python 3 + pybind11 are found).
add_subdirectory(python)
