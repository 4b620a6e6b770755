# lvi_view: a map (PLY/PCD) and trajectories (TUM/KITTI) into one self-contained HTML page.
if(NOT TARGET lvi::viewer OR NOT TARGET lvi::io)
  message(STATUS "lvi_view: needs lvi::viewer and lvi::io; skipping")
  return()
endif()
lvi_add_example(NAME lvi_view SOURCES main.cpp DEPS lvi::viewer lvi::io)
