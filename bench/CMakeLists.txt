add_executable(v4d_common_bench common_bench.cc)
target_link_libraries(v4d_common_bench PRIVATE v4d::common benchmark::benchmark v4d_compile_options)

add_executable(v4d_mvd_bench mvd_bench.cc)
target_link_libraries(v4d_mvd_bench PRIVATE v4d::mvd benchmark::benchmark v4d_compile_options)
