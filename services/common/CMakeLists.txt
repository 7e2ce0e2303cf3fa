cadre_add_library(NAME common SRCS src/error.cpp PUBLIC_DEPS fmt::fmt)
