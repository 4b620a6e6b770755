# The lvi_slam Python module (pybind11): option LVI_BUILD_PYTHON, ON by default when Python 3
# (interpreter + headers) and pybind11 are found and lvi_slam is the top-level project. The module lands in <build>/python (use
# PYTHONPATH=<build>/python) and installs to LVI_PYTHON_INSTALL_DIR under the prefix. The pytest
# suite (python/tests) is registered with CTest (label python) when an interpreter of the same
# version can import numpy and pytest (docs/python.md).
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
set(lvi_python_default OFF)
if(Python3_FOUND AND pybind11_FOUND AND LVI_IS_TOP_LEVEL)
  set(lvi_python_default ON)
endif()
option(LVI_BUILD_PYTHON "Build the lvi_slam Python module (needs Python 3 headers and pybind11)" ${lvi_python_default})
if(NOT LVI_BUILD_PYTHON)
  message(STATUS "lvi_slam Python module: not built (LVI_BUILD_PYTHON=OFF, or Python 3 / pybind11 not found)")
  return()
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(WARNING "LVI_BUILD_PYTHON is ON but Python 3 development files or pybind11 were not found "
                  "(apt-get install python3-dev pybind11-dev): the Python module is not built")
  return()
endif()
foreach(dep lvi_io lvi_sim lvi_eval lvi_lio lvi_viewer)
  if(NOT TARGET ${dep})
    message(WARNING "lvi_slam Python module: ${dep} is not built; the module is not built")
    return()
  endif()
endforeach()

pybind11_add_module(lvi_python MODULE
  src/module.cpp src/bind_io.cpp src/bind_sim.cpp src/bind_eval.cpp src/bind_lio.cpp src/bind_viewer.cpp
  src/bind_slam.cpp)
set_target_properties(lvi_python PROPERTIES OUTPUT_NAME lvi_slam
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(lvi_python PRIVATE lvi::io lvi::sim lvi::eval lvi::lio lvi::viewer)
option(LVI_PYTHON_BIND_SLAM "Bind the LviSlam facade (needs lvi::slam)" ON)
if(TARGET lvi_slam AND LVI_PYTHON_BIND_SLAM)
  target_link_libraries(lvi_python PRIVATE lvi::slam)
  target_compile_definitions(lvi_python PRIVATE LVI_PYTHON_WITH_SLAM=1)
else()
  message(STATUS "lvi_slam Python module: lvi::slam not built (or LVI_PYTHON_BIND_SLAM=OFF): LviSlam not bound (HAVE_SLAM = False)")
  target_compile_definitions(lvi_python PRIVATE LVI_PYTHON_WITH_SLAM=0)
endif()
lvi_set_warnings(lvi_python PRIVATE)

set(LVI_PYTHON_INSTALL_DIR
    "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages"
    CACHE STRING "Where `cmake --install` puts the lvi_slam module (relative: under the prefix)")
install(TARGETS lvi_python LIBRARY DESTINATION ${LVI_PYTHON_INSTALL_DIR})
message(STATUS "lvi_slam Python module: PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR} (build tree), "
               "<prefix>/${LVI_PYTHON_INSTALL_DIR} (install)")

# pytest: needs numpy and pytest in an interpreter of the module's Python version. The configured
# interpreter first, then the system's (Debian's python3-numpy / python3-pytest live there).
if(LVI_BUILD_TESTS)
  set(lvi_pytest_python "")
  foreach(candidate ${Python3_EXECUTABLE} /usr/bin/python3)
    if(NOT lvi_pytest_python AND EXISTS ${candidate})
      execute_process(COMMAND ${candidate} -c
        "import sys, numpy, pytest; print('%d.%d' % sys.version_info[:2])"
        OUTPUT_VARIABLE v OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rc ERROR_QUIET)
      if(rc EQUAL 0 AND v STREQUAL "${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}")
        set(lvi_pytest_python ${candidate})
      endif()
    endif()
  endforeach()
  if(lvi_pytest_python)
    add_test(NAME python_pytest
      COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR} PYTHONDONTWRITEBYTECODE=1
              ${lvi_pytest_python} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python_pytest PROPERTIES LABELS python TIMEOUT 600)
    add_test(NAME python_import
      COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}
              ${lvi_pytest_python} -c "import lvi_slam; print(lvi_slam.__file__)")
    set_tests_properties(python_import PROPERTIES LABELS python)
  else()
    message(STATUS "lvi_slam Python tests not registered: no Python ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR} "
                   "with numpy and pytest (apt-get install python3-numpy python3-pytest)")
  endif()
endif()
