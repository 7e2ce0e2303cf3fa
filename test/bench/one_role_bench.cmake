# one_role_bench: one-role-per-agent reorganization (branch and bound, GLPK, and HiGHS through
# one_role_highs.py) on random organizations; services/reorg/README.md has the table.
add_executable(one_role_bench ${CMAKE_CURRENT_SOURCE_DIR}/one_role_bench.cpp)
target_link_libraries(one_role_bench PRIVATE cadre::reorg_core)
target_compile_definitions(one_role_bench PRIVATE CADRE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
cadre_apply_flags(one_role_bench)
