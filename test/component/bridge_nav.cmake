# Navigation against cadre-sim's World and emulated P3-AT (sonar), with the bridge's ARCOS driver
# and BaseLink, in one thread with simulated time (no DDS, no sockets beyond a socketpair).
cadre_add_test(NAME bridge_nav_sim_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/bridge_nav_sim_test.cpp
  DEPS cadre::bridge_base cadre::bridge_core cadre::sim_world cadre::arcos fmt::fmt
  LABELS component TIMEOUT 120)
