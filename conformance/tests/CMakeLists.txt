v4d_add_test(v4d_conformance_test
  SOURCES sha256_test.cc vectors_test.cc damage_sweep_test.cc
  LIBS v4d::conformance)
target_compile_definitions(v4d_conformance_test PRIVATE V4D_CONFORMANCE_VECTORS="${V4D_CONFORMANCE_VECTORS}")

# The runner on the checked-in vectors: the libraries in process, then v4d's command line through
# the command protocol (what a third-party decoder is checked with).
add_test(NAME conformance.vectors_in_process COMMAND v4d-conformance check "${V4D_CONFORMANCE_VECTORS}")
add_test(NAME conformance.vectors_through_protocol
         COMMAND v4d-conformance check "${V4D_CONFORMANCE_VECTORS}" --decoder $<TARGET_FILE:v4d>
                 --work "${CMAKE_CURRENT_BINARY_DIR}/protocol-work")
# The generator rebuilds the checked-in vectors byte for byte (it never overwrites them).
add_test(NAME conformance.generator_reproduces_vectors
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/generator_reproduces_vectors.sh" $<TARGET_FILE:v4d-conformance>
                 "${V4D_CONFORMANCE_VECTORS}" "${CMAKE_CURRENT_BINARY_DIR}/regenerated")
add_test(NAME conformance.specs_name_every_vector
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/spec_names_vectors.sh" "${PROJECT_SOURCE_DIR}/spec"
                 "${V4D_CONFORMANCE_VECTORS}")

v4d_add_header_tests(v4d_conformance "${CMAKE_CURRENT_SOURCE_DIR}/../include")

# Every NIfTI file of the test data Debian's python3-nibabel and python3-dipy install either
# round-trips through MVD and DLLO (nibabel sees the same voxels and geometry) or is refused with
# a message naming the reason. Reads the installed packages (scripts/bootstrap), not the cache.
add_test(NAME conformance.real_data_walk
         COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/real_data_walk.py" $<TARGET_FILE:v4d>)
set_tests_properties(conformance.real_data_walk PROPERTIES TIMEOUT 120)
