# lvi::loop_lcnet — LC-Net, the learned overlap-and-yaw loop detector (ONNX models run through
# OpenCV's DNN module; training code in tools/lcnet/), and its polar BEV projection.
find_package(OpenCV QUIET COMPONENTS core dnn)
if(NOT OpenCV_FOUND)
  message(STATUS "lvi::loop_lcnet: OpenCV dnn not found; skipping LC-Net")
  return()
endif()
lvi_add_library(NAME loop_lcnet
  SOURCES polar_bev.cpp lcnet_detector.cpp
  PUBLIC_DEPS lvi::core
  PRIVATE_DEPS opencv_core opencv_dnn)
# The shipped models (tools/lcnet/models); LVI_LCNET_MODEL_DIR in the environment overrides it.
target_compile_definitions(lvi_loop_lcnet PRIVATE
  LVI_LCNET_DEFAULT_MODEL_DIR="${PROJECT_SOURCE_DIR}/tools/lcnet/models")

# Plug LC-Net into lvi::loop's detector factory (makeLoopDetector("lcnet"), src/loop/
# detector_factory.cpp). src/loop is configured before this folder, so its target exists here.
if(TARGET lvi_loop)
  target_link_libraries(lvi_loop PRIVATE lvi_loop_lcnet)
  target_compile_definitions(lvi_loop PRIVATE LVI_LOOP_HAVE_LCNET=1)
endif()
