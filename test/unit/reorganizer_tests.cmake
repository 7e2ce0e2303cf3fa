# The reorganizer: known answers, policies, and a randomized comparison with the exhaustive
# reference solver.
cadre_add_test(NAME reorganizer_test
  SRCS reorganizer_test.cpp reorganizer_property_test.cpp
  DEPS cadre::reorg_core LABELS unit)
