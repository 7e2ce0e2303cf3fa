# cadre::bridge_core: the robot's Execution Component logic (OBAA): robot config, device health ->
# possesses, navigation (map, grid A*, sonar avoidance, recovery), the IED role behaviours, the Role Control Component and the event outbox.
# Plain C++ with Eigen: no DDS, no device I/O (the outbox's state file is behind a port).
# The robot config loader reuses services/reorg/config's YAML reader (its private header), so
# every cadre config file reports errors the same way; yaml-cpp stays private.
cadre_add_library(NAME bridge_core
  SRCS
    src/geometry.cpp
    src/path_follower.cpp
    src/health.cpp
    src/robot_config.cpp
    src/roles.cpp
    src/role_control.cpp
    src/outbox.cpp
    src/sender.cpp
    src/nav_map.cpp
    src/grid_planner.cpp
    src/avoidance.cpp
    src/navigator.cpp
    src/detection_confirm.cpp
    src/pose_history.cpp
  PUBLIC_DEPS cadre::common cadre::reorg_core Eigen3::Eigen
  PRIVATE_DEPS cadre::reorg_config yaml-cpp)
target_include_directories(cadre_bridge_core PRIVATE ${PROJECT_SOURCE_DIR}/services/reorg/config/src)
