# libFuzzer target for the DLLO reader (clang only, -DV4D_BUILD_FUZZERS=ON).
add_executable(fuzz_dllo_reader fuzz_dllo_reader.cc)
target_compile_options(fuzz_dllo_reader PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_dllo_reader PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_dllo_reader PRIVATE v4d::dllo v4d_compile_options)
