# The conformance suite: the vector generator and checker (library + v4d-conformance), the
# checked-in vectors (vectors/), the tests that hold them to their manifests, the real-data cache
# and the nibabel interoperability test.
set(V4D_CONFORMANCE_VECTORS "${CMAKE_CURRENT_SOURCE_DIR}/vectors")

add_library(v4d_conformance
  src/assembler.cc
  src/base_files.cc
  src/check.cc
  src/command_decoder.cc
  src/features.cc
  src/generate.cc
  src/negative_vectors.cc
  src/positive_vectors.cc
  src/reference_decoder.cc
  src/sha256.cc
)
add_library(v4d::conformance ALIAS v4d_conformance)
target_include_directories(v4d_conformance PUBLIC include PRIVATE src)
target_link_libraries(v4d_conformance PUBLIC v4d::mvd v4d::dllo v4d::render nlohmann_json::nlohmann_json
                      PRIVATE v4d_compile_options)

add_executable(v4d-conformance runner/main.cc)
target_compile_definitions(v4d-conformance PRIVATE V4D_CONFORMANCE_VECTORS="${V4D_CONFORMANCE_VECTORS}")
target_link_libraries(v4d-conformance PRIVATE v4d::conformance v4d_compile_options)

if(V4D_BUILD_TESTS)
  add_test(NAME fetch_real_data
           COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/data/fetch-real-data" "${V4D_REAL_DATA_DIR}")
  set_tests_properties(fetch_real_data PROPERTIES FIXTURES_SETUP real_data TIMEOUT 600)
  add_test(NAME conformance.nibabel_interop
           COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/tests/nibabel_interop.sh" $<TARGET_FILE:v4d> "${V4D_REAL_DATA_DIR}")
  set_tests_properties(conformance.nibabel_interop PROPERTIES FIXTURES_REQUIRED real_data)
  add_subdirectory(tests)
endif()
