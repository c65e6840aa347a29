v4d_add_test(v4d_dllo_test
  SOURCES forest_test.cc llo_test.cc working_tree_test.cc
  LIBS v4d::dllo v4d_test_util)

v4d_add_header_tests(v4d_dllo "${CMAKE_CURRENT_SOURCE_DIR}/../include")
