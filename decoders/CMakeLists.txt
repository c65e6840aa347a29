add_library(v4d_render
  src/brick_frame.cc
  src/brick_source.cc
  src/camera.cc
  src/playback.cc
  src/plugin_loader.cc
  src/cell_grid.cc
  src/cell_groups.cc
  src/dirty_region.cc
  src/gradient_volume.cc
  src/ray_caster.cc
  src/renderer.cc
  src/tf_table.cc
  src/transfer_function.cc
)
add_library(v4d::render ALIAS v4d_render)
target_include_directories(v4d_render PUBLIC include PRIVATE src)
# sqrt and friends inline, without the errno path (results are the same).
target_compile_options(v4d_render PRIVATE -fno-math-errno)
target_link_libraries(v4d_render PUBLIC v4d::common v4d::mvd v4d::dllo ${CMAKE_DL_LIBS}
                      PRIVATE nlohmann_json::nlohmann_json v4d_compile_options)
# Where render::plugin_folders looks besides V4D_PLUGIN_PATH (cmake/V4dRendererPlugin.cmake).
set_source_files_properties(src/plugin_loader.cc PROPERTIES COMPILE_DEFINITIONS
  "V4D_BUILD_TREE=\"${CMAKE_BINARY_DIR}\";V4D_BUILD_PLUGIN_DIR=\"${V4D_BUILD_PLUGIN_DIR}\";V4D_INSTALLED_PLUGIN_DIR=\"${V4D_INSTALLED_PLUGIN_DIR}\"")

add_subdirectory(plugins/xray)
if(V4D_BUILD_TESTS)
  add_subdirectory(tests)
endif()
