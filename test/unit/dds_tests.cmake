# Unit tests of the reorganization service's wire mapping (no network: only Cyclone's allocator).
cadre_add_test(NAME dds_mapping_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/dds_mapping_test.cpp
  DEPS cadre::reorg_dds cadre::testing
  LABELS unit)
