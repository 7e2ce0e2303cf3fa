# cadre::dds: the C++ layer over the Cyclone DDS C API (README.md). Generic: no cadre topic types.
cadre_add_library(NAME dds
  SRCS
    src/error.cpp
    src/qos.cpp
    src/entity.cpp
    src/waitset.cpp
    src/liveliness.cpp
    src/profiles.cpp
  # PUBLIC: the typed Reader<T>/Writer<T> templates call the C API from the headers.
  PUBLIC_DEPS cadre::common CycloneDDS::ddsc)
