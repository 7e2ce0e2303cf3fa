# Unit tests of the ARCOS driver (robot_bridge/drivers/arcos) and the P3-AT emulator.
cadre_add_test(NAME arcos_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/arcos_codec_test.cpp
  DEPS cadre::arcos
  LABELS unit)
# Driver + emulator over socketpairs, ptys and TCP loopback; simulated time, no sleeps.
cadre_add_test(NAME arcos_driver_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/arcos_driver_test.cpp
  DEPS cadre::arcos cadre::p3at_emulator
  LABELS unit)
