add_library(v4d_mvd
  src/dec_reader.cc
  src/enc_encoder.cc
  src/enc_gov.cc
  src/format.cc
)
add_library(v4d::mvd ALIAS v4d_mvd)
target_include_directories(v4d_mvd PUBLIC include PRIVATE src)
target_link_libraries(v4d_mvd PUBLIC v4d::common PRIVATE v4d_compile_options)

if(V4D_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(V4D_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
