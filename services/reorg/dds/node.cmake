# cadre::reorg_node: one cadre-reorgd replica on DDS (ReorgNode). Included from CMakeLists.txt.
cadre_add_library(NAME reorg_node
  SRCS ${CMAKE_CURRENT_LIST_DIR}/src/reorg_node.cpp
  PUBLIC_DEPS cadre::reorg_dds cadre::reorg_journal cadre::reorg_raft)
