cadre_add_test(NAME plan_test SRCS plan_test.cpp DEPS cadre::reorg_plan cadre::testing LABELS unit TIMEOUT 300)
