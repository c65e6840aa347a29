foreach(case IN ITEMS version_and_help usage_errors_exit_2 failures_exit_1
                      phantom_convert_round_trip metrics_report_errors
                      phantom_types_and_determinism mvd_encode_decode_within_bound
                      mvd_lossless_and_info mvd_damage_reported
                      dllo_encode_decode_verify_info compare_images
                      render_frames_and_playback render_wide_voxel_types)
  add_test(NAME cli.${case}
           COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh" $<TARGET_FILE:v4d> ${case})
endforeach()

# The tool as gzip and zstd users expect it: streams, links, existing outputs, signals, stdin and
# stdout, damaged files, one-line usage errors.
foreach(case IN ITEMS output_streams_devices_and_links interrupted_commands_leave_no_temporary
                      directory_input_named damaged_files_decode_the_intact_steps
                      write_errors_name_the_output quiet_json_and_exit_codes usage_errors_are_one_line
                      gzip_conventions progress_only_on_a_terminal physical_bound_and_non_finite_voxels)
  add_test(NAME cli.conventions.${case}
           COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/conventions_test.sh" $<TARGET_FILE:v4d> ${case})
endforeach()

# What v4d shows a person: the default TF on real data, compare --diff, the demo's labels.
foreach(case IN ITEMS default_tf_fits_the_data compare_writes_a_difference_image demo_labels_its_contact_sheet)
  add_test(NAME cli.view.${case}
           COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/view_test.sh" $<TARGET_FILE:v4d> ${case} "${V4D_REAL_DATA_DIR}")
endforeach()
set_tests_properties(cli.view.default_tf_fits_the_data PROPERTIES FIXTURES_REQUIRED real_data)

# Renderer plugins: --renderer xray through the loaded plugin against the images of the renderer
# once linked in, --list-renderers, broken plugins (decoders/tests/plugins).
foreach(case IN ITEMS xray_plugin_renders_as_the_linked_renderer_did list_renderers_names_each_and_its_file
                      broken_plugins_are_named_and_skipped)
  add_test(NAME cli.plugins.${case}
           COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/plugins_test.sh" $<TARGET_FILE:v4d> ${case}
                   $<TARGET_FILE_DIR:v4d_test_plugin_clash> "${CMAKE_CURRENT_SOURCE_DIR}/data")
endforeach()
