# robot_bridge: the Execution Component (drivers, core, dds, sim, app) and the test agent.
# CADRE_SKIP_BRIDGE_PARTS (a list, e.g. "core;app") leaves parts out of a local build.
set(CADRE_SKIP_BRIDGE_PARTS "" CACHE STRING "robot_bridge parts to leave out of this build (development only)")
foreach(part drivers/arcos drivers/can drivers/camera core dds sim app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt AND NOT part IN_LIST CADRE_SKIP_BRIDGE_PARTS)
    add_subdirectory(${part})
  endif()
endforeach()
add_subdirectory(test_agent)  # uses dds
