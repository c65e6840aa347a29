v4d_add_test(v4d_render_test
  SOURCES block_walk_test.cc brick_source_test.cc camera_test.cc cell_groups_test.cc dirty_region_test.cc gradient_volume_test.cc playback_test.cc plugin_test.cc ray_caster_test.cc transfer_function_test.cc
  LIBS v4d::render v4d_xray_renderer v4d_test_util)
# block_walk_test.cc, cell_groups_test.cc, dirty_region_test.cc and gradient_volume_test.cc test internal pieces of the ray-caster.
target_include_directories(v4d_render_test PRIVATE ../src)
v4d_add_header_tests(v4d_render "${CMAKE_CURRENT_SOURCE_DIR}/../include")
