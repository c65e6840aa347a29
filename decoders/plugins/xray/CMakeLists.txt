# A renderer from outside the library, loaded at run time: xray.so in the build tree's plugin
# folder, installed into LIBDIR/v4d/plugins. It compiles against the public render headers and
# links none of v4d (cmake/V4dRendererPlugin.cmake says why).
v4d_add_renderer_plugin(v4d_xray_plugin xray SOURCES xray_renderer.cc)
install(TARGETS v4d_xray_plugin LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}/v4d/plugins")
