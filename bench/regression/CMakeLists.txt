# The size regression test (built with the tests, not only with the benchmarks: ctest runs it).
add_executable(v4d_size_regression size_regression.cc)
target_link_libraries(v4d_size_regression PRIVATE v4d::mvd v4d::dllo v4d_compile_options)
add_test(NAME bench.size_regression
         COMMAND v4d_size_regression check "${CMAKE_CURRENT_SOURCE_DIR}/sizes.csv")
