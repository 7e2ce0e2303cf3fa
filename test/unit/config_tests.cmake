# Tests of cadre::reorg_config (the YAML loaders). Included by test/unit/CMakeLists.txt.
cadre_add_test(NAME config_test SRCS config_test.cpp DEPS cadre::reorg_config LABELS unit)
