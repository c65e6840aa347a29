# Small broken and odd renderer plugins for the loader's tests (plugins/*.cc), in a folder of
# their own: the tool's plugin folder holds only working ones.
set(V4D_TEST_PLUGIN_DIR "${CMAKE_CURRENT_BINARY_DIR}/test_plugins")
set(v4d_test_plugins)
foreach(plugin IN ITEMS no_table wrong_version registration_throws registration_fails clash)
  v4d_add_renderer_plugin(v4d_test_plugin_${plugin} ${plugin} OUTPUT_DIRECTORY "${V4D_TEST_PLUGIN_DIR}"
                          SOURCES plugins/${plugin}.cc)
  list(APPEND v4d_test_plugins v4d_test_plugin_${plugin})
endforeach()

v4d_add_test(v4d_render_test
  SOURCES block_walk_test.cc brick_source_test.cc camera_test.cc cell_groups_test.cc dirty_region_test.cc gradient_volume_test.cc playback_test.cc plugin_test.cc ray_caster_test.cc transfer_function_test.cc
  LIBS v4d_test_util)
# The plugin tests load plugins into this executable (plugin_test.cc).
v4d_renderer_plugin_host(v4d_render_test)
add_dependencies(v4d_render_test v4d_xray_plugin ${v4d_test_plugins})
target_compile_definitions(v4d_render_test PRIVATE V4D_TEST_PLUGIN_DIR="${V4D_TEST_PLUGIN_DIR}"
                           V4D_BUILD_PLUGIN_DIR="${V4D_BUILD_PLUGIN_DIR}" V4D_INSTALLED_PLUGIN_DIR="${V4D_INSTALLED_PLUGIN_DIR}")
# block_walk_test.cc, cell_groups_test.cc, dirty_region_test.cc and gradient_volume_test.cc test internal pieces of the ray-caster.
target_include_directories(v4d_render_test PRIVATE ../src)
v4d_add_header_tests(v4d_render "${CMAKE_CURRENT_SOURCE_DIR}/../include")
