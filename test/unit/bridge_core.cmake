# Unit tests of robot_bridge/core (cadre::bridge_core): geometry, roles, RCC, health, config,
# outbox (incarnations, state folder, lock), the sender rules (acks, terms) and the scaled clock
# (--time-scale: role periods and recovery timers in the world's time).
cadre_add_test(NAME bridge_core_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/bridge_core_geometry_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/bridge_core_roles_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/bridge_core_rcc_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/bridge_core_health_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/bridge_core_config_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/bridge_core_outbox_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/bridge_core_sender_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/bridge_core_objects_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/bridge_core_scaled_clock_test.cpp
  DEPS cadre::bridge_core cadre::reorg_config nlohmann_json::nlohmann_json
  LABELS unit)
# cadre-bridge and cadre-test-agent refuse a state folder they cannot use, or a state file another
# process holds, with exit code 2 and before they touch DDS (so: unit tier, milliseconds).
if(TARGET cadre-bridge AND TARGET cadre-test-agent)
cadre_add_test(NAME bridge_state_cli_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/bridge_state_cli_test.cpp
  DEPS cadre::bridge_core fmt::fmt
  LABELS unit TIMEOUT 60)
target_compile_definitions(bridge_state_cli_test PRIVATE
  CADRE_BRIDGE="$<TARGET_FILE:cadre-bridge>"
  CADRE_TEST_AGENT="$<TARGET_FILE:cadre-test-agent>"
  CADRE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(bridge_state_cli_test cadre-bridge cadre-test-agent)
endif()
