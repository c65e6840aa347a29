v4d_add_test(v4d_mvd_test
  SOURCES mvd_test.cc spec_layout_test.cc
  LIBS v4d::mvd ZLIB::ZLIB)
v4d_add_header_tests(v4d_mvd "${CMAKE_CURRENT_SOURCE_DIR}/../include")
