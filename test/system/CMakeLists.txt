# System tier: several processes, kill -9, SIGSTOP, restarts, network namespaces. Label `system`.
# Needs cadre-reorgd (services/reorg/app) and cadre-test-agent (robot_bridge/test_agent).

# cadre-system-watch: a pure DDS reader of cadre/replicas and cadre/acks for the system tests
# (one line per sample on stdout; system_watch.cpp has the format).
add_executable(cadre-system-watch system_watch.cpp)
target_link_libraries(cadre-system-watch PRIVATE cadre::reorg_dds cadre::dds cadre::idl fmt::fmt)
cadre_apply_flags(cadre-system-watch)

# One replica (reorgd_system_test.cpp), three replicas on loopback (reorgd_replication_test.cpp)
# and in network namespaces (reorgd_partition_test.cpp; skipped without root).
cadre_add_test(NAME reorgd_system_test
  SRCS reorgd_system_test.cpp reorgd_replication_test.cpp reorgd_partition_test.cpp
  DEPS cadre::testing cadre::reorg_core cadre::reorg_config cadre::reorg_journal fmt::fmt
  LABELS system
  TIMEOUT 240)
target_compile_definitions(reorgd_system_test PRIVATE
  CADRE_REORGD="$<TARGET_FILE:cadre-reorgd>"
  CADRE_TEST_AGENT="$<TARGET_FILE:cadre-test-agent>"
  CADRE_SYSTEM_WATCH="$<TARGET_FILE:cadre-system-watch>")
add_dependencies(reorgd_system_test cadre-reorgd cadre-test-agent cadre-system-watch)

# The IED team in simulation: cadre-sim + cadre-bridge per robot + cadre-reorgd + a test agent.
cadre_add_test(NAME team_sim_test
  SRCS team_sim_test.cpp
  DEPS cadre::testing fmt::fmt
  LABELS system
  TIMEOUT 300)
target_compile_definitions(team_sim_test PRIVATE
  CADRE_REORGD="$<TARGET_FILE:cadre-reorgd>"
  CADRE_TEST_AGENT="$<TARGET_FILE:cadre-test-agent>"
  CADRE_SIM="$<TARGET_FILE:cadre-sim>"
  CADRE_BRIDGE="$<TARGET_FILE:cadre-bridge>")
add_dependencies(team_sim_test cadre-reorgd cadre-test-agent cadre-sim cadre-bridge)
include(${CMAKE_CURRENT_SOURCE_DIR}/console.cmake)

# The whole IED mission as the demo runs it (deploy/sim-team.sh at 3x real time, faults on the
# way), the lab world and sim11: every IED disposed, one IdentifyObject goal per object, no robot
# blocked over 20 s, faults survived (mission_test.cpp). Each run is bounded by the script (270 s
# and 300 s of real time) plus the report. The sim11 test is disabled until that mission
# completes (mission_test.cpp says why).
cadre_add_test(NAME mission_test
  SRCS mission_test.cpp
  DEPS fmt::fmt nlohmann_json::nlohmann_json
  LABELS system
  TIMEOUT 590
  RUN_SERIAL)  # alone: the team's bridges and cadre-sim take most of two cores, and agents' 500 ms
               # liveliness leases expire on a machine loaded past that (agents lost, goals moved)
target_compile_definitions(mission_test PRIVATE CADRE_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(mission_test cadre-reorgd cadre-sim cadre-bridge cadre-console cadre-mission-report)
