# Programs of the reorganization service. main.cpp files stay short: flags, load, wire, run.
cadre_add_executable(NAME cadre-plan SRCS plan_main.cpp DEPS cadre::reorg_plan CLI11::CLI11)
