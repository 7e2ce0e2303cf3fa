# cadre::can: SocketCAN frame I/O (CAN_RAW and a seqpacket pipe), can-utils text, CANopen-lite,
# the payload objects and PayloadBus (the bridge side of the payload nodes). README.md.
cadre_add_library(NAME can
  SRCS src/frame.cpp src/frame_stream.cpp src/socketcan.cpp src/text_format.cpp src/canopen.cpp
       src/payload_objects.cpp src/payload_bus.cpp
  PUBLIC_DEPS cadre::common)
