# A renderer outside the library: it links v4d::render's public interface and nothing else.
add_library(v4d_xray_renderer xray_renderer.cc)
target_include_directories(v4d_xray_renderer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(v4d_xray_renderer PUBLIC v4d::render PRIVATE v4d_compile_options)
