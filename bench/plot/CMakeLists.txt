# Line charts for benchmark reports, drawn without a plotting library or font files.
add_library(v4d_plot STATIC line_plot.cc bitmap_font.cc)
# Users include "plot/line_plot.h".
target_include_directories(v4d_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(v4d_plot PUBLIC v4d::common PRIVATE v4d_compile_options)

if(V4D_BUILD_TESTS)
  v4d_add_test(v4d_plot_test SOURCES line_plot_test.cc LIBS v4d_plot)
endif()
