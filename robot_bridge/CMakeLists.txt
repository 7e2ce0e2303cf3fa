# robot_bridge: the Execution Component (drivers, core, sim) and the test agent.
add_subdirectory(test_agent)
foreach(part drivers/arcos drivers/can drivers/camera core sim app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
