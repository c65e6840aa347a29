add_executable(v4d_common_bench common_bench.cc)
target_link_libraries(v4d_common_bench PRIVATE v4d::common benchmark::benchmark v4d_compile_options)

add_executable(v4d_mvd_bench mvd_bench.cc)
target_link_libraries(v4d_mvd_bench PRIVATE v4d::mvd benchmark::benchmark v4d_compile_options)

add_executable(v4d_dllo_bench dllo_bench.cc)
target_link_libraries(v4d_dllo_bench PRIVATE v4d::dllo v4d::mvd benchmark::benchmark v4d_compile_options)

# ZFP is a benchmark-only dependency: never linked into the libraries. (zstd is a library
# dependency: block payloads use it.)
find_package(zfp CONFIG REQUIRED)
add_executable(v4d_codec_compare codec_compare.cc)
target_link_libraries(v4d_codec_compare PRIVATE v4d::mvd v4d::dllo zfp::zfp zstd::libzstd_shared ZLIB::ZLIB nlohmann_json::nlohmann_json
                      v4d_compile_options)

add_executable(v4d_render_bench render_bench.cc)
target_link_libraries(v4d_render_bench PRIVATE v4d::render v4d::mvd benchmark::benchmark v4d_compile_options)
target_compile_definitions(v4d_render_bench PRIVATE V4D_BENCH_TF="${CMAKE_CURRENT_SOURCE_DIR}/tf/vessels-ct.json")

# The thesis's per-dataset tables: rendering cycle times, table 4.9, bytes read per step (plotted).
add_executable(v4d_thesis_tables thesis_tables.cc)
target_link_libraries(v4d_thesis_tables PRIVATE v4d::render v4d::mvd v4d::dllo v4d_plot nlohmann_json::nlohmann_json
                      v4d_compile_options)
