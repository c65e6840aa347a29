# libFuzzer target for the MVD reader (clang only, -DV4D_BUILD_FUZZERS=ON).
add_executable(fuzz_mvd_reader fuzz_mvd_reader.cc)
target_compile_options(fuzz_mvd_reader PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_mvd_reader PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_mvd_reader PRIVATE v4d::mvd v4d_compile_options)
