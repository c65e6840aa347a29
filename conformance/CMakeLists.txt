# The conformance suite (vectors, runner) comes with the conformance issue. For now this folder
# holds the real-data cache that the tests use, and the nibabel interoperability test.
if(V4D_BUILD_TESTS)
  add_test(NAME fetch_real_data
           COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/data/fetch-real-data" "${V4D_REAL_DATA_DIR}")
  set_tests_properties(fetch_real_data PROPERTIES FIXTURES_SETUP real_data TIMEOUT 600)
  add_test(NAME conformance.nibabel_interop
           COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/tests/nibabel_interop.sh" $<TARGET_FILE:v4d> "${V4D_REAL_DATA_DIR}")
  set_tests_properties(conformance.nibabel_interop PROPERTIES FIXTURES_REQUIRED real_data)
endif()
