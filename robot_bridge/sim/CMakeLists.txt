# robot_bridge/sim: the simulator parts (cadre-sim); each part is added once it exists.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/camera/CMakeLists.txt)
  add_subdirectory(camera)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/can/CMakeLists.txt)
  add_subdirectory(can)
endif()
