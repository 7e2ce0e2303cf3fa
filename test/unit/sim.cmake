# cadre-sim: the world (loader, physics, devices, knobs), the client sockets and the binary.
cadre_add_test(NAME sim_test
  SRCS sim_world_test.cpp sim_client_test.cpp sim_app_test.cpp
  DEPS cadre::sim_world cadre::sim_client cadre::arcos cadre::can cadre::camera opencv_core opencv_imgproc
  LABELS unit TIMEOUT 120)
target_compile_definitions(sim_test PRIVATE CADRE_SIM="$<TARGET_FILE:cadre-sim>")
add_dependencies(sim_test cadre-sim)
