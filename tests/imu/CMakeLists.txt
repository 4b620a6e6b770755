lvi_add_test(NAME test_imu_preintegration SOURCES test_imu_preintegration.cpp DEPS lvi::imu)
lvi_add_test(NAME test_imu_factor SOURCES test_imu_factor.cpp DEPS lvi::imu)
lvi_add_test(NAME test_imu_propagation SOURCES test_imu_propagation.cpp DEPS lvi::imu)
lvi_add_test(NAME test_imu_initialization SOURCES test_imu_initialization.cpp DEPS lvi::imu)
# Real data (skips unless LVI_DATA_DIR is set); needs the EuRoC/TUM readers of lvi::io.
if(TARGET lvi::io)
  lvi_add_test(NAME test_imu_euroc SOURCES test_imu_euroc.cpp DEPS lvi::imu lvi::io LABELS data)
endif()
# Noise-free preintegration against the simulator's ground truth.
if(TARGET lvi::sim)
  lvi_add_test(NAME test_imu_on_simulator SOURCES test_imu_on_simulator.cpp DEPS lvi::imu lvi::sim)
endif()
# The optimised preintegration step against reference kernels (preintegration_reference.hpp).
lvi_add_test(NAME test_imu_preintegration_kernel SOURCES test_imu_preintegration_kernel.cpp DEPS lvi::imu)
