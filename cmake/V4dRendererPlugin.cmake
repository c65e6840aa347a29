# Renderer plugins (decoders/include/render/renderer_plugin.h): shared modules that a program
# loads at run time with dlopen.
#
# A plugin links none of v4d: it calls the loading program's render and v4d functions, which that
# program exports (v4d_renderer_plugin_host). A plugin with its own copy of the libraries would
# keep its own renderer registry, thread pool and type information, apart from the program's.

# Where the build tree keeps its plugins: beside the v4d tool, so that the tool works uninstalled
# (render::plugin_folders looks here when the running program lies in the build tree).
set(V4D_BUILD_PLUGIN_DIR "${CMAKE_BINARY_DIR}/tools/plugins")
set(V4D_INSTALLED_PLUGIN_DIR "${CMAKE_INSTALL_FULL_LIBDIR}/v4d/plugins")

# The headers a plugin compiles against, and nothing to link.
add_library(v4d_renderer_plugin_sdk INTERFACE)
foreach(lib IN ITEMS v4d_render v4d_common v4d_mvd v4d_dllo)
  target_include_directories(v4d_renderer_plugin_sdk INTERFACE $<TARGET_PROPERTY:${lib},INTERFACE_INCLUDE_DIRECTORIES>)
endforeach()

# v4d_add_renderer_plugin(TARGET FILE_NAME [OUTPUT_DIRECTORY DIR] SOURCES...): a MODULE named
# FILE_NAME.so in DIR (default: the build tree's plugin folder). Only the v4d_renderer_plugin
# table is exported (V4D_RENDERER_PLUGIN marks it), so that no symbol of the plugin stands in
# for the program's own.
function(v4d_add_renderer_plugin target file_name)
  cmake_parse_arguments(ARG "" "OUTPUT_DIRECTORY" "SOURCES" ${ARGN})
  if(NOT ARG_OUTPUT_DIRECTORY)
    set(ARG_OUTPUT_DIRECTORY "${V4D_BUILD_PLUGIN_DIR}")
  endif()
  add_library(${target} MODULE ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE v4d_renderer_plugin_sdk v4d_compile_options)
  set_target_properties(${target} PROPERTIES PREFIX "" OUTPUT_NAME "${file_name}" SUFFIX ".so"
                        LIBRARY_OUTPUT_DIRECTORY "${ARG_OUTPUT_DIRECTORY}"
                        CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
endfunction()

# v4d_renderer_plugin_host(TARGET): an executable that loads renderer plugins exports its symbols
# to them, and holds the whole render library, so that a plugin finds any of its functions, not
# only those the program happens to call.
function(v4d_renderer_plugin_host target)
  set_target_properties(${target} PROPERTIES ENABLE_EXPORTS ON)
  target_link_libraries(${target} PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,v4d_render>")
endfunction()
