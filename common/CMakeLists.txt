add_library(v4d_common
  src/atomic_file.cc
  src/temporary_files.cc
  src/block_coding.cc
  src/gov_container.cc
  src/gzip_stream.cc
  src/output_sink.cc
  src/prequantization.cc
  src/byte_io.cc
  src/byte_source.cc
  src/crc32.cc
  src/deflate.cc
  src/image.cc
  src/image_io_exr.cc
  src/image_io_png.cc
  src/image_text.cc
  src/large_allocation.cc
  src/metrics.cc
  src/nifti_io.cc
  src/phantom.cc
  src/raw_io.cc
  src/read_ahead.cc
  src/sequence_io.cc
  src/status.cc
  src/thread_pool.cc
  src/volume.cc
  src/volume_info_block.cc
  src/volume_sequence.cc
  src/zstd_frame.cc
)
add_library(v4d::common ALIAS v4d_common)
target_include_directories(v4d_common PUBLIC include)
target_link_libraries(v4d_common
  PUBLIC Threads::Threads
  PRIVATE ZLIB::ZLIB zstd::libzstd_shared PNG::PNG Freetype::Freetype OpenEXR::OpenEXR NIFTI2::nifti2 nlohmann_json::nlohmann_json
          v4d_compile_options)

if(V4D_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(V4D_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
