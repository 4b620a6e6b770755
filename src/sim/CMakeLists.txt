# lvi::sim — synthetic worlds, ray casting, LiDAR/camera/IMU models, trajectories, scenarios.
# Every .cpp in this folder is part of the library (add files without editing this list).
file(GLOB LVI_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
lvi_add_library(NAME sim SOURCES ${LVI_SIM_SOURCES} PUBLIC_DEPS lvi::core)
# Unity build (LVI_UNITY_BUILD, cmake/LviHelpers.cmake): these define the same file-local constants
# as lidar_model.cpp (kPi, kDeg), so each is compiled on its own.
set_source_files_properties(scenario.cpp texture.cpp trajectory.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# world.cpp: World::Impl holds an anonymous-namespace type (its BVH); in a unity file that is
# -Wsubobject-linkage (an error with -Werror), so it is compiled on its own as well.
set_source_files_properties(world.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
