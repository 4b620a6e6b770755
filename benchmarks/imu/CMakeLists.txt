lvi_add_benchmark(NAME bench_imu SOURCES bench_imu.cpp DEPS lvi::imu)
# The reference preintegration kernels live with the tests (tests/imu/preintegration_reference.hpp).
target_include_directories(bench_imu PRIVATE ${PROJECT_SOURCE_DIR}/tests/imu)
# Fixed-work driver for valgrind --tool=callgrind instruction counts (see the file's header).
add_executable(imu_step_driver imu_step_driver.cpp)
target_link_libraries(imu_step_driver PRIVATE lvi::imu)
target_include_directories(imu_step_driver PRIVATE ${PROJECT_SOURCE_DIR}/tests/imu)
lvi_set_warnings(imu_step_driver PRIVATE)
