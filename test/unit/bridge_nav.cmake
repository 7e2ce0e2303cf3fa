# Navigation in robot_bridge/core (cadre::bridge_core): the grid planner on the known map,
# sonar/bumper avoidance, the navigator's recovery, and the navigation keys of robot files.
cadre_add_test(NAME bridge_nav_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/bridge_nav_test.cpp
  DEPS cadre::bridge_core cadre::reorg_config fmt::fmt
  LABELS unit)
# BaseLink (robot_bridge/app cadre::bridge_base): the world pose across reconnects, sensing, log lines.
cadre_add_test(NAME bridge_base_link_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/bridge_base_link_test.cpp
  DEPS cadre::bridge_base
  LABELS unit)
# Where the patroller puts what its camera sees, against cadre-sim's World and renderer: the pose
# at each frame's capture (PoseHistory), the detector and the Patroller, simulated time.
cadre_add_test(NAME bridge_camera_sim_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/bridge_camera_sim_test.cpp
  DEPS cadre::bridge_base cadre::bridge_core cadre::sim_world cadre::camera cadre::arcos fmt::fmt opencv_imgcodecs
  LABELS unit TIMEOUT 120)
