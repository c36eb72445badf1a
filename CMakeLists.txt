# MobilePoser C++: one CMake library per folder under src/ (docs/architecture.md "Layout").
cmake_minimum_required(VERSION 3.22)
project(mobileposer VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MP_WERROR "Treat warnings as errors on project targets (CI)" OFF)
option(MP_BUILD_TESTS "Build the GoogleTest suites" ON)
option(MP_BUILD_BENCH "Build the Google Benchmark micro benchmarks" ON)
set(MP_SANITIZE "" CACHE STRING
    "Sanitizers every target is compiled and linked with, e.g. address,undefined (docs/style.md §12)")
option(MP_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; docs/style.md §12)" OFF)

if(MP_SANITIZE)
  # Global, so the static libraries, tests, fuzz targets and the CLI the e2e tests run are all
  # instrumented. -fno-sanitize-recover: a UBSan report fails the test instead of scrolling by.
  # -g1: line tables for the reports at a fraction of full debug info's compile time.
  add_compile_options(-fsanitize=${MP_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=${MP_SANITIZE})
  set(MP_SANITIZER_ENV
      "ASAN_OPTIONS=detect_leaks=1:detect_stack_use_after_return=1:strict_init_order=1"
      "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1"
      "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/sanitizers/lsan.supp:print_suppressions=0")
endif()
if(MP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MP_FUZZ needs clang (libFuzzer): configure with the fuzz preset, "
                        "or -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  # Coverage feedback in every library the targets reach; only the targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  # pch_defines/time_macros/include_file_*: required for ccache hits with precompiled headers
  # (ccache manual, "Precompiled headers").
  set(CMAKE_C_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env
      "CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime" ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_C_COMPILER_LAUNCHER})
endif()

find_package(Torch REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
# libzip's CMake package file references its command-line tools (not installed with the -dev
# package), so it is found through pkg-config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
find_package(tomlplusplus REQUIRED)
find_package(cxxopts REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

# LibTorch as an interface target whose headers count as system headers, so our warning flags
# (and -Werror in CI) apply to our code only.
add_library(mp_torch INTERFACE)
target_include_directories(mp_torch SYSTEM INTERFACE ${TORCH_INCLUDE_DIRS})
target_link_libraries(mp_torch INTERFACE ${TORCH_LIBRARIES})
separate_arguments(MP_TORCH_CXX_FLAGS UNIX_COMMAND "${TORCH_CXX_FLAGS}")
target_compile_options(mp_torch INTERFACE ${MP_TORCH_CXX_FLAGS})

add_library(mp_hdf5 INTERFACE)
target_include_directories(mp_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(mp_hdf5 INTERFACE ${HDF5_C_LIBRARIES})
target_compile_definitions(mp_hdf5 INTERFACE ${HDF5_DEFINITIONS})

include(cmake/mp_targets.cmake)

add_subdirectory(src)
add_subdirectory(bench)
include(cmake/install.cmake)
if(MP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(MP_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
