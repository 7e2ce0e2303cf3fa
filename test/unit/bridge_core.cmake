# Unit tests of robot_bridge/core (cadre::bridge_core): geometry, roles, RCC, health, config, outbox.
cadre_add_test(NAME bridge_core_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/bridge_core_geometry_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/bridge_core_roles_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/bridge_core_rcc_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/bridge_core_health_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/bridge_core_config_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/bridge_core_outbox_test.cpp
  DEPS cadre::bridge_core cadre::reorg_config
  LABELS unit)
