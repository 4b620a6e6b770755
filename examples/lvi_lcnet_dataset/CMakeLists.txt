# lvi_lcnet_dataset: simulator scans → polar BEV images + ground-truth poses, LC-Net's training data.
if(NOT TARGET lvi::sim OR NOT TARGET lvi::loop_lcnet)
  message(STATUS "lvi_lcnet_dataset: lvi::sim or lvi::loop_lcnet is not built; skipping")
  return()
endif()
lvi_add_example(NAME lvi_lcnet_dataset SOURCES main.cpp DEPS lvi::sim lvi::loop_lcnet)
