# Component tier: real Cyclone DDS on the loopback interface (config/cyclonedds/loopback.xml),
# each test process on its own domain id (test/support: cadre/testing/dds_domain.hpp). Label `component`.

# A writer in another process, for liveliness and ownership tests (the test forks and execs it).
add_executable(liveliness_peer liveliness_peer.cpp)
target_link_libraries(liveliness_peer PRIVATE cadre::dds cadre::idl)
target_compile_definitions(liveliness_peer PRIVATE CADRE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
cadre_apply_flags(liveliness_peer)

cadre_add_test(NAME dds_component_test
  SRCS
    dds_layer_test.cpp
    topics_test.cpp
    liveliness_test.cpp
    ownership_test.cpp
  DEPS cadre::dds cadre::reorg_dds cadre::idl cadre::testing
  LABELS component
  TIMEOUT 60)
target_compile_definitions(dds_component_test PRIVATE
  CADRE_LIVELINESS_PEER="$<TARGET_FILE:liveliness_peer>")
add_dependencies(dds_component_test liveliness_peer)

# ReorgNode alone in the test process (the service's DDS loop, without cadre-reorgd).
cadre_add_test(NAME reorg_node_component_test
  SRCS reorg_node_test.cpp
  DEPS cadre::reorg_node cadre::reorg_config cadre::reorg_dds cadre::dds cadre::idl cadre::testing
  LABELS component
  TIMEOUT 60)

# The senders' DDS sides (AgentLink, ConsoleNode) against a stand-in service: sender_links.cmake.
include(${CMAKE_CURRENT_SOURCE_DIR}/sender_links.cmake OPTIONAL)

# Navigation end to end against the emulator (bridge_nav.cmake).
include(${CMAKE_CURRENT_SOURCE_DIR}/bridge_nav.cmake OPTIONAL)
