# cadre::can_emulator: emulated CAN payload nodes (trace detector, gripper) for cadre-sim and tests.
cadre_add_library(NAME can_emulator SRCS src/payload_nodes.cpp PUBLIC_DEPS cadre::can cadre::common)
