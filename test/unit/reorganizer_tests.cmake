# The reorganizer: known answers, policies, and a randomized comparison with the exhaustive
# reference solver; random walks of the Control Component checking its reported potentials.
cadre_add_test(NAME reorganizer_test
  SRCS reorganizer_test.cpp reorganizer_property_test.cpp control_property_test.cpp
  DEPS cadre::reorg_core cadre::testing LABELS unit)
# The team's object table (objects.hpp): carried objects, position_sigma, snapshots.
cadre_add_test(NAME objects_test SRCS objects_test.cpp DEPS cadre::reorg_core cadre::testing LABELS unit)
