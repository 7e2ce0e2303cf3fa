# Navigation in robot_bridge/core (cadre::bridge_core): the grid planner on the known map,
# sonar/bumper avoidance, the navigator's recovery, and the navigation keys of robot files.
cadre_add_test(NAME bridge_nav_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/bridge_nav_test.cpp
  DEPS cadre::bridge_core cadre::reorg_config fmt::fmt
  LABELS unit)
