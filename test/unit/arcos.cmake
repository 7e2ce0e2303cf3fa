# Unit tests of the ARCOS driver (robot_bridge/drivers/arcos) and the P3-AT emulator.
cadre_add_test(NAME arcos_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/arcos_codec_test.cpp
  DEPS cadre::arcos
  LABELS unit)
