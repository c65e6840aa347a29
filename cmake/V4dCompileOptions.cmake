# Warning, sanitizer and fuzzer flags shared by every v4d target, via the interface library
# v4d_compile_options (link it PRIVATE).
add_library(v4d_compile_options INTERFACE)
target_compile_options(v4d_compile_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wcast-align -Wimplicit-fallthrough)
# Bit-exact decoding across compilers and CPUs: no fused multiply-add contraction in the
# floating-point paths that encoder and decoder must evaluate identically (quantized coding).
target_compile_options(v4d_compile_options INTERFACE -ffp-contract=off)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 reports false -Wrestrict overlaps inside std::string's operator+ at -O3 (GCC bug
  # 105329) and false -Wstringop-overflow in std::vector::insert (GCC bug 106199).
  target_compile_options(v4d_compile_options INTERFACE -Wno-restrict -Wno-stringop-overflow)
endif()
if(V4D_WERROR)
  target_compile_options(v4d_compile_options INTERFACE -Werror)
endif()

if(V4D_SANITIZE)
  # Applied globally so that GoogleTest main, the libraries and the tests agree on the runtime.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

if(V4D_BUILD_FUZZERS)
  # Coverage instrumentation for everything the fuzz targets reach; the targets add -fsanitize=fuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# v4d_add_test(NAME SOURCES... LIBS...): one GoogleTest executable, registered test by test so
# that ctest reports (and runs in parallel) every case.
function(v4d_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;PROPERTIES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main v4d_compile_options)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${ARG_PROPERTIES})
endfunction()

# v4d_add_header_tests(TARGET INCLUDE_DIR PREFIX): compiles each public header alone, proving it
# is self-contained (after dav1d's tests/header_test.c).
function(v4d_add_header_tests target include_dir)
  file(GLOB_RECURSE headers RELATIVE "${include_dir}" CONFIGURE_DEPENDS "${include_dir}/*.h")
  set(sources)
  foreach(header IN LISTS headers)
    string(MAKE_C_IDENTIFIER "${header}" id)
    set(src "${CMAKE_CURRENT_BINARY_DIR}/header_test/${id}.cc")
    file(CONFIGURE OUTPUT "${src}" CONTENT "#include <${header}>\n#include <${header}>  // twice: include guard\n")
    list(APPEND sources "${src}")
  endforeach()
  add_library(${target}_header_test OBJECT ${sources})
  target_link_libraries(${target}_header_test PRIVATE ${target} v4d_compile_options)
endfunction()
