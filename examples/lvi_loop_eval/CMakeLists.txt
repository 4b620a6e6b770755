# lvi_loop_eval: precision–recall of loop detectors on simulator scenarios (docs/loop_closure.md).
if(NOT TARGET lvi::loop_sim OR NOT CLI11_FOUND)
  message(STATUS "lvi_loop_eval: needs lvi::loop_sim and CLI11; skipping")
  return()
endif()
lvi_add_example(NAME lvi_loop_eval SOURCES main.cpp DEPS lvi::loop_sim lvi::loop CLI11::CLI11)
