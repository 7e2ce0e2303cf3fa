# Unit tier: pure, milliseconds. Label `unit`.
cadre_add_test(NAME goal_model_test
  SRCS goal_model_test.cpp goal_tree_test.cpp organization_test.cpp
  DEPS cadre::reorg_core cadre::testing LABELS unit)

# Each fragment belongs to one component's tests.
include(${CMAKE_CURRENT_SOURCE_DIR}/reorganizer_tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/config_tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/plan_tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/dds_tests.cmake OPTIONAL)

cadre_add_test(NAME control_test SRCS control_test.cpp DEPS cadre::reorg_core cadre::testing LABELS unit)
cadre_add_test(NAME codec_test SRCS codec_test.cpp DEPS cadre::reorg_core cadre::testing LABELS unit)
# Robot bridge units: each component's tests in its own file (present once the component is).
foreach(part arcos can camera bridge_core bridge_nav sim console)
  include(${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake OPTIONAL)
endforeach()
# Raft under cadre-reorgd (services/reorg/raft, journal, core/replicated): one fragment each.
foreach(part raft_store raft_codec replicated raft_sim raft_fixture_sim)
  include(${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake OPTIONAL)
endforeach()
