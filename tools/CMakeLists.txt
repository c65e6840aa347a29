add_executable(v4d
  v4d/args.cc
  v4d/cmd_compare.cc
  v4d/cmd_convert.cc
  v4d/cmd_demo.cc
  v4d/cmd_info.cc
  v4d/cmd_metrics.cc
  v4d/cmd_codec.cc
  v4d/cmd_phantom.cc
  v4d/cmd_render.cc
  v4d/command_io.cc
  v4d/main.cc
  v4d/sequence_input.cc
)
target_link_libraries(v4d PRIVATE v4d::common v4d::mvd v4d::dllo nlohmann_json::nlohmann_json v4d_compile_options)
# Renderers come from plugins loaded at run time (--renderer, --list-renderers): the tool exports
# its symbols to them, and building it builds the plugins of this tree.
v4d_renderer_plugin_host(v4d)
add_dependencies(v4d v4d_xray_plugin)
target_compile_definitions(v4d PRIVATE V4D_VERSION="${PROJECT_VERSION}" V4D_INSTALLED_PLUGIN_DIR="${V4D_INSTALLED_PLUGIN_DIR}")
install(TARGETS v4d RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")

if(V4D_BUILD_TESTS)
  add_subdirectory(tests)
endif()
