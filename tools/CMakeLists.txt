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
target_link_libraries(v4d PRIVATE v4d::common v4d::mvd v4d::dllo v4d::render v4d_xray_renderer nlohmann_json::nlohmann_json v4d_compile_options)
target_compile_definitions(v4d PRIVATE V4D_VERSION="${PROJECT_VERSION}")

if(V4D_BUILD_TESTS)
  add_subdirectory(tests)
endif()
