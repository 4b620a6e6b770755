# lvi_ablation: the paper's Table I modes on a simulator scenario, as a Markdown table.
if(NOT TARGET lvi_example_common OR NOT TARGET lvi::sim OR NOT CLI11_FOUND)
  message(STATUS "lvi_ablation: needs lvi_example_common (yaml-cpp), lvi::sim and CLI11; skipping")
  return()
endif()
lvi_add_example(NAME lvi_ablation SOURCES main.cpp DEPS lvi_example_common lvi::sim CLI11::CLI11)
