# Unit tests of the operator console's core: the command parser, the model and the views
# (golden outputs in golden/console/; CADRE_UPDATE_GOLDEN=1 rewrites them), its sender id, and the
# console over other organizations' vocabularies (wildfire's console: section, one written in the
# test); and the organization file's console: section as the loader checks it.
cadre_add_test(NAME console_core_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/console_parser_test.cpp ${CMAKE_CURRENT_LIST_DIR}/console_views_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/console_identity_test.cpp ${CMAKE_CURRENT_LIST_DIR}/console_vocabulary_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/console_script_test.cpp
  DEPS cadre::console_core cadre::testing
  LABELS unit)
cadre_add_test(NAME console_section_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/console_section_test.cpp
  DEPS cadre::reorg_config
  LABELS unit)
