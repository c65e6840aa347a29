v4d_add_test(v4d_dllo_test
  SOURCES dllo_file_test.cc forest_test.cc format_test.cc llo_test.cc traversal_test.cc working_tree_test.cc
  LIBS v4d::dllo v4d_test_util)

v4d_add_test(v4d_dllo_real_data_test
  SOURCES real_data_dllo_test.cc
  LIBS v4d::dllo v4d_test_util
  PROPERTIES FIXTURES_REQUIRED real_data)
target_compile_definitions(v4d_dllo_real_data_test PRIVATE V4D_REAL_DATA_DIR="${V4D_REAL_DATA_DIR}")

v4d_add_header_tests(v4d_dllo "${CMAKE_CURRENT_SOURCE_DIR}/../include")
# format_test.cc checks the library's internal byte layout.
target_include_directories(v4d_dllo_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../src)
