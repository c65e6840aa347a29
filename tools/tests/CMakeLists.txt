foreach(case IN ITEMS version_and_help usage_errors_exit_2 failures_exit_1
                      phantom_convert_round_trip metrics_report_errors
                      phantom_types_and_determinism mvd_encode_decode_within_bound
                      mvd_lossless_and_info mvd_damage_reported
                      dllo_encode_decode_verify_info compare_images
                      render_frames_and_playback)
  add_test(NAME cli.${case}
           COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh" $<TARGET_FILE:v4d> ${case})
endforeach()
