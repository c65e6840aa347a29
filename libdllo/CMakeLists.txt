add_library(v4d_dllo
  src/encoder.cc
  src/forest.cc
  src/format.cc
  src/llo.cc
  src/reader.cc
  src/traversal.cc
  src/working_tree.cc
)
add_library(v4d::dllo ALIAS v4d_dllo)
target_include_directories(v4d_dllo PUBLIC include PRIVATE src)
target_link_libraries(v4d_dllo PUBLIC v4d::common PRIVATE v4d_compile_options)

if(V4D_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(V4D_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
