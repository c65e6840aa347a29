# Helpers shared by the tests of every library (temp folders, NIfTI header comparison).
add_library(v4d_test_util STATIC test_util.cc)
target_include_directories(v4d_test_util PUBLIC .)
target_link_libraries(v4d_test_util PUBLIC v4d::common GTest::gtest PRIVATE NIFTI2::nifti2 v4d_compile_options)

v4d_add_test(v4d_common_test
  SOURCES
    atomic_file_test.cc
    block_coding_test.cc
    byte_source_test.cc
    byte_io_test.cc
    crc32_test.cc
    deflate_test.cc
    gov_container_test.cc
    image_test.cc
    image_io_test.cc
    image_text_test.cc
    metrics_test.cc
    nifti_io_test.cc
    phantom_test.cc
    prequantization_test.cc
    raw_io_test.cc
    read_ahead_test.cc
    status_test.cc
    thread_pool_test.cc
    volume_test.cc
    zstd_frame_test.cc
  LIBS v4d::common v4d_test_util NIFTI2::nifti2)
target_include_directories(v4d_common_test PRIVATE ../src)  # the internals some tests reach

# Real NIfTI files from Debian's python3-nibabel, fetched into a git-ignored cache by the
# fixture below; the tests fail (not skip) when the files are missing.
v4d_add_test(v4d_real_data_test
  SOURCES real_data_test.cc
  LIBS v4d::common v4d_test_util NIFTI2::nifti2
  PROPERTIES FIXTURES_REQUIRED real_data)
target_compile_definitions(v4d_real_data_test PRIVATE
  V4D_REAL_DATA_DIR="${V4D_REAL_DATA_DIR}")

v4d_add_header_tests(v4d_common "${CMAKE_CURRENT_SOURCE_DIR}/../include")
