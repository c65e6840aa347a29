# libFuzzer targets (clang only, -DV4D_BUILD_FUZZERS=ON). Run one with, e.g.:
#   build-fuzz/common/fuzz/fuzz_sequence_input -max_total_time=60 -rss_limit_mb=2048 CORPUS_DIR
add_executable(fuzz_sequence_input fuzz_sequence_input.cc)
target_compile_options(fuzz_sequence_input PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_sequence_input PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_sequence_input PRIVATE v4d::common v4d_compile_options)
