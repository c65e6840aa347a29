cmake_minimum_required(VERSION 3.25)
project(v4d VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Time-varying (4D) volume data: MVD and DLLO formats, decoders, renderer")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(V4D_BUILD_TESTS "Build the unit tests (GoogleTest)" ON)
option(V4D_BUILD_BENCHMARKS "Build the Google Benchmark suites in bench/" OFF)
option(V4D_BUILD_FUZZERS "Build the libFuzzer targets (clang only)" OFF)
option(V4D_SANITIZE "Build everything with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
# CI (which sets CI=true) builds with warnings as errors; elsewhere a newer compiler's new warning
# should not stop a build.
if(DEFINED ENV{CI})
  set(v4d_werror_default ON)
else()
  set(v4d_werror_default OFF)
endif()
option(V4D_WERROR "Treat compiler warnings as errors (default ON when CI is set)" ${v4d_werror_default})

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(V4dCompileOptions)

find_package(ZLIB REQUIRED)
find_package(zstd CONFIG REQUIRED)  # libzstd-dev ships zstdConfig.cmake
find_package(PNG REQUIRED)
find_package(Freetype REQUIRED)  # labels on images (v4d/image_text.h)
find_package(OpenEXR REQUIRED)
find_package(NIFTI2 MODULE REQUIRED)  # cmake/FindNIFTI2.cmake: see why there
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)

if(V4D_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
endif()
if(V4D_BUILD_FUZZERS AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "V4D_BUILD_FUZZERS needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

# Real NIfTI files for tests, fetched by conformance/data/fetch-real-data (a ctest fixture).
set(V4D_REAL_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/conformance/data/real" CACHE PATH
    "Cache folder for the real NIfTI test files")

add_subdirectory(common)
add_subdirectory(libmvd)
add_subdirectory(libdllo)
include(V4dRendererPlugin)  # after the libraries whose headers plugins compile against
add_subdirectory(decoders)
add_subdirectory(tools)
add_subdirectory(conformance)
add_subdirectory(bench/plot)  # the PNG line plots of bench/ (tested with the rest)
if(V4D_BUILD_TESTS)
  add_subdirectory(bench/regression)  # the encoded-size regression test runs in ctest
endif()
if(V4D_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
