# lvi::imu — IMU noise model, on-manifold preintegration (Forster et al. 2017), the IMU factor
# residual, filter propagation with deskew, and initialisation. Eigen only.
lvi_add_library(NAME imu
  SOURCES
    imu_params.cpp
    preintegration.cpp
    imu_factor.cpp
    propagation.cpp
    initialization.cpp
  PUBLIC_DEPS lvi::core)
# Unity build (LVI_UNITY_BUILD, cmake/LviHelpers.cmake): same file-local helper as
# preintegration.cpp (fmt), so it is compiled on its own.
set_source_files_properties(initialization.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
