# CAN payloads: robot_bridge/drivers/can and robot_bridge/sim/can (unit tier; no kernel CAN needed).
cadre_add_test(NAME can_test
  SRCS can_text_test.cpp can_stream_test.cpp can_payload_test.cpp
  DEPS cadre::can cadre::can_emulator LABELS unit)
