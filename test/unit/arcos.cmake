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
# The P3-AT emulator as a MobileSim stand-in (robot_bridge/sim/p3at, issue 13 §4): a raw ARCOS
# client and the bridge's BaseDriver against it over socketpairs, and cadre-sim's SIP period over TCP.
cadre_add_test(NAME p3at_emulator_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/p3at_emulator_test.cpp
  DEPS cadre::p3at_emulator cadre::arcos cadre::sim_world
  LABELS unit TIMEOUT 60)
