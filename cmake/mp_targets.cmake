# Helpers that give every project target the same flags, so precompiled headers can be shared
# with REUSE_FROM (which requires identical compile options).

function(mp_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
  if(MP_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# A precompiled <torch/torch.h> shared by the torch-heavy libraries (docs/style.md §11).
set(MP_TORCH_PCH_TARGET "" CACHE INTERNAL "")
function(mp_use_torch_pch target)
  if(CMAKE_DISABLE_PRECOMPILE_HEADERS)
    return()
  endif()
  if(NOT MP_TORCH_PCH_TARGET)
    target_precompile_headers(${target} PRIVATE <torch/torch.h>)
    set(MP_TORCH_PCH_TARGET ${target} CACHE INTERNAL "")
  else()
    target_precompile_headers(${target} REUSE_FROM ${MP_TORCH_PCH_TARGET})
  endif()
endfunction()

# mp_library(<name> SOURCES ... DEPS ...): static library mp_<name>, alias mp::<name>,
# includes rooted at src/.
function(mp_library name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(mp_${name} STATIC ${A_SOURCES})
  add_library(mp::${name} ALIAS mp_${name})
  target_include_directories(mp_${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>)
  target_link_libraries(mp_${name} PUBLIC ${A_DEPS} PRIVATE ${A_PRIVATE_DEPS})
  if(MP_SANITIZE)
    # Instrumented objects need the sanitizer runtime in whatever links them, an installed app too.
    target_link_options(mp_${name} INTERFACE -fsanitize=${MP_SANITIZE})
  endif()
  mp_warnings(mp_${name})
endfunction()

# mp_test(<lib> SOURCES ... DEPS ...): one GoogleTest executable per library, registered with ctest.
function(mp_test name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name}_tests ${A_SOURCES})
  target_link_libraries(${name}_tests PRIVATE ${A_DEPS} mp_test_support GTest::gtest GTest::gtest_main)
  target_include_directories(${name}_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests)
  mp_warnings(${name}_tests)
  target_compile_definitions(${name}_tests PRIVATE MP_DEFAULT_BINARY="${PROJECT_BINARY_DIR}/mobileposer"
                             MP_SOURCE_DIR_FALLBACK="${PROJECT_SOURCE_DIR}")
  # One ctest entry per executable: each test process loads LibTorch (~0.5 s), so per-test
  # registration would spend most of the suite's time starting processes.
  add_test(NAME ${name} COMMAND ${name}_tests --gtest_brief=1)
  # GoogleTest's TempDir() (every fixture folder) inside this build: two builds' suites (plain and
  # sanitizer) can run at once without sharing /tmp/<name> folders.
  set(tmp "${PROJECT_BINARY_DIR}/Testing/tmp/${name}")
  file(MAKE_DIRECTORY "${tmp}")
  set(env "MP_BINARY=${PROJECT_BINARY_DIR}/mobileposer;MP_SOURCE_DIR=${PROJECT_SOURCE_DIR};TEST_TMPDIR=${tmp}")
  if(MP_SANITIZE)
    # Inherited by the CLI processes the e2e tests start (docs/style.md §12).
    list(APPEND env ${MP_SANITIZER_ENV})
  endif()
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${env}")
endfunction()
