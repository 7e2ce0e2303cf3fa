# Unit tests of the operator console's core: the command parser, the model and the views
# (golden outputs in golden/console/; CADRE_UPDATE_GOLDEN=1 rewrites them), and its sender id.
cadre_add_test(NAME console_core_test
  SRCS ${CMAKE_CURRENT_LIST_DIR}/console_parser_test.cpp ${CMAKE_CURRENT_LIST_DIR}/console_views_test.cpp
       ${CMAKE_CURRENT_LIST_DIR}/console_identity_test.cpp
  DEPS cadre::console_core cadre::testing
  LABELS unit)
