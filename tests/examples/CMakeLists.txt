# Tests of the example binaries and their shared code (examples/common). examples/ is added after
# tests/, so the targets are checked by the conditions that create them.
if(NOT LVI_BUILD_EXAMPLES OR NOT yaml-cpp_FOUND OR NOT TARGET lvi::lio OR NOT TARGET lvi::io OR NOT TARGET lvi::eval)
  message(STATUS "tests/examples: the example binaries are not built; skipping")
  return()
endif()

lvi_add_test(NAME test_example_common SOURCES test_example_common.cpp DEPS lvi_example_common LABELS examples)
target_compile_definitions(test_example_common PRIVATE
  LVI_EXAMPLE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/examples/configs")

if(NOT CLI11_FOUND OR NOT TARGET lvi::sim)
  return()
endif()

# lvi_simulate writes a short `parking` run (8 s, seed 3) in each format; lvi_run reads it back
# through the format's reader and must reproduce the trajectory (ATE after SE(3) alignment).
set(e2e ${CMAKE_CURRENT_SOURCE_DIR}/run_e2e.cmake)
set(work ${CMAKE_CURRENT_BINARY_DIR}/e2e)
# Each KEY=VALUE argument becomes -DKEY=VALUE of the script (without the -D, cmake -P ignores it).
function(lvi_e2e name)
  set(defs ${ARGN})
  list(TRANSFORM defs PREPEND "-D")
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DRUN=$<TARGET_FILE:lvi_run> -DSIM=$<TARGET_FILE:lvi_simulate>
           -DWORK=${work}/${name} ${defs} -P ${e2e})
  set_tests_properties(${name} PROPERTIES LABELS "examples;e2e" TIMEOUT 300 SKIP_REGULAR_EXPRESSION "SKIP: ")
endfunction()

# Bounds: 8 s of parking (~25 m) gives ATE of a few centimetres with the IMU (docs/usage.md has
# the measured values); the bounds leave a margin of about 3x.
lvi_e2e(e2e_lvi_run_sim EXTRA=--sim|parking|--duration|8|--seed|3 MIN_FRAMES=70 MAX_ATE=0.15
        EXPECT_FILES=map.ply|map.pcd|trajectory.png)
lvi_e2e(e2e_lvi_run_sim_config EXTRA=--sim|parking|--duration|6|--config|${PROJECT_SOURCE_DIR}/examples/configs/vlp16.yaml|--no-backend
        MIN_FRAMES=50 MAX_ATE=0.15)
lvi_e2e(e2e_lvi_run_kitti FORMAT=kitti FLAG=--kitti MIN_FRAMES=70 MAX_ATE=0.5)
lvi_e2e(e2e_lvi_run_kitti_raw FORMAT=kitti-raw FLAG=--kitti-raw MIN_FRAMES=70 MAX_ATE=0.15)
lvi_e2e(e2e_lvi_run_mulran FORMAT=mulran FLAG=--mulran MIN_FRAMES=70 MAX_ATE=0.15)
# The camera (issues #8, #9): the simulator's rig gives intrinsics, distortion, T_imu_cam and the
# time offset. 8 s of parking: LVIO and VIO-only run end to end and take camera updates; bounds
# ~3x the measured ATE (docs/usage.md "Modes").
lvi_e2e(e2e_lvi_run_sim_lvio EXTRA=--sim|parking|--duration|8|--seed|3|--mode|lvio MIN_FRAMES=70 MAX_ATE=0.15
        MIN_IMAGE_UPDATES=20 EXPECT_MODE=LVIO)
lvi_e2e(e2e_lvi_run_sim_vio EXTRA=--sim|parking|--duration|8|--seed|3|--mode|vio|--no-backend MIN_FRAMES=70 MAX_ATE=0.3
        MIN_IMAGE_UPDATES=20 EXPECT_MODE=VIO)
# A bad camera configuration is refused with status 2 and a message naming what is missing:
# intrinsics without fx, and LVIO asked for on a source without a camera (MulRan).
lvi_e2e(e2e_lvi_run_bad_camera_config EXTRA=--sim|parking|--duration|2|--config|${CMAKE_CURRENT_SOURCE_DIR}/configs/camera_missing_fx.yaml
        EXPECT_RC=2 "EXPECT_STDERR=camera.intrinsics.fx: missing")
lvi_e2e(e2e_lvi_run_lvio_without_camera FORMAT=mulran DURATION=2 FLAG=--mulran EXTRA=--mode|lvio EXPECT_RC=2
        "EXPECT_STDERR=gives no camera calibration")
# EuRoC (camera + IMU, no LiDAR; issue #8): lvi_simulate writes a stereo pair (cam0, cam1 0.3 m to
# its right, sensor.yaml for both); lvi_run --euroc runs stereo VIO (depth from cam0/cam1 matching,
# docs/vision.md §7) in --mode vio and auto (80 pairs at 10 Hz). Measured (session 5, `ctest -R
# e2e_lvi_run_euroc_vio -V`): ATE 0.0542 m (max 0.0856 m), 50 of 79 images updated; bound ~3x.
lvi_e2e(e2e_lvi_run_euroc_vio FORMAT=euroc DURATION=8 FLAG=--euroc EXTRA=--mode|vio MIN_FRAMES=70 MAX_ATE=0.16
        MIN_IMAGE_UPDATES=40 EXPECT_MODE=VIO)
lvi_e2e(e2e_lvi_run_euroc_auto FORMAT=euroc DURATION=8 FLAG=--euroc MIN_FRAMES=70 MAX_ATE=0.16
        MIN_IMAGE_UPDATES=40 EXPECT_MODE=VIO)
# LIO / LVIO need a LiDAR (status 3); a missing cam1 calibration or key is status 2 naming it.
lvi_e2e(e2e_lvi_run_euroc_lio FORMAT=euroc DURATION=2 FLAG=--euroc EXTRA=--mode|lio EXPECT_RC=3 "EXPECT_STDERR=EuRoC has no LiDAR")
lvi_e2e(e2e_lvi_run_euroc_no_cam1 FORMAT=euroc DURATION=2 FLAG=--euroc REMOVE=mav0/cam1/sensor.yaml EXPECT_RC=2
        "EXPECT_STDERR=missing mav0/cam1/sensor.yaml")
lvi_e2e(e2e_lvi_run_euroc_missing_key FORMAT=euroc DURATION=2 FLAG=--euroc DROP_YAML_KEY=mav0/cam1/sensor.yaml|intrinsics
        EXPECT_RC=2 "EXPECT_STDERR=mav0/cam1/sensor.yaml: missing key 'intrinsics'")
# The real EuRoC MH_01 of ../shared/data has IMU, calibration and ground truth but no images: status 3, a message.
lvi_e2e(e2e_lvi_run_euroc_mh01_no_images REQUIRE_ENV=LVI_DATA_DIR DATA=@ENV@/euroc_mh01 FLAG=--euroc EXPECT_RC=3
        "EXPECT_STDERR=has no images")
# Bad input: exit status 2 with a message.
lvi_e2e(e2e_lvi_run_bad_config EXTRA=--config|/nonexistent.yaml EXPECT_RC=2 "EXPECT_STDERR=cannot open")
lvi_e2e(e2e_lvi_run_bad_flag EXTRA=--no-such-flag EXPECT_RC=2)
# The six real KITTI 00 scans of ../shared/data (a flat folder) through --kitti.
lvi_e2e(e2e_lvi_run_kitti00_first6 REQUIRE_ENV=LVI_DATA_DIR DATA=@ENV@/kitti_00_first6 FLAG=--kitti MIN_FRAMES=6)
