add_executable(v4d_common_bench common_bench.cc)
target_link_libraries(v4d_common_bench PRIVATE v4d::common benchmark::benchmark v4d_compile_options)

add_executable(v4d_mvd_bench mvd_bench.cc)
target_link_libraries(v4d_mvd_bench PRIVATE v4d::mvd benchmark::benchmark v4d_compile_options)

# The comparison codecs are benchmark-only dependencies: never linked into the libraries.
find_package(zfp CONFIG REQUIRED)
find_package(zstd CONFIG REQUIRED)
add_executable(v4d_codec_compare codec_compare.cc)
target_link_libraries(v4d_codec_compare PRIVATE v4d::mvd zfp::zfp zstd::libzstd_shared v4d_compile_options)
