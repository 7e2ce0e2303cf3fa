# command_codec_bench: the replicated log's command codec (services/reorg/README.md has the numbers).
add_executable(command_codec_bench ${CMAKE_CURRENT_SOURCE_DIR}/command_codec_bench.cpp)
target_link_libraries(command_codec_bench PRIVATE cadre::reorg_core benchmark::benchmark fmt::fmt)
cadre_apply_flags(command_codec_bench)
