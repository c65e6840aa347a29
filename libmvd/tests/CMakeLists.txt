v4d_add_test(v4d_mvd_test
  SOURCES mvd_test.cc spec_layout_test.cc
  LIBS v4d::mvd v4d_test_util ZLIB::ZLIB)

v4d_add_test(v4d_mvd_real_data_test
  SOURCES real_data_mvd_test.cc
  LIBS v4d::mvd v4d_test_util
  PROPERTIES FIXTURES_REQUIRED real_data)
target_compile_definitions(v4d_mvd_real_data_test PRIVATE V4D_REAL_DATA_DIR="${V4D_REAL_DATA_DIR}")

v4d_add_header_tests(v4d_mvd "${CMAKE_CURRENT_SOURCE_DIR}/../include")
