# libFuzzer targets for the readers of untrusted bytes (docs/style.md §12), built with MP_FUZZ=ON
# (clang). Seeds: corpus/<target>/, written by make_corpus.sh from fixtures. Run: scripts/fuzz.sh.

# mp_fuzz(<target> DEPS ...): executable fuzz_<target> from <target>_fuzz.cpp.
function(mp_fuzz target)
  cmake_parse_arguments(A "" "" "DEPS" ${ARGN})
  add_executable(fuzz_${target} ${target}_fuzz.cpp)
  target_link_libraries(fuzz_${target} PRIVATE ${A_DEPS})
  target_include_directories(fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  mp_warnings(fuzz_${target})
  set_property(GLOBAL APPEND PROPERTY MP_FUZZ_TARGETS fuzz_${target})
endfunction()

mp_fuzz(npy DEPS mp::io)
mp_fuzz(npz DEPS mp::io)
mp_fuzz(zip DEPS mp::io)
mp_fuzz(pickle DEPS mp::io)
mp_fuzz(state_dict DEPS mp::io)
mp_fuzz(pt_dataset DEPS mp::io)
mp_fuzz(dataset DEPS mp::io mp_hdf5)
mp_fuzz(packet DEPS mp::live)
mp_fuzz(sensorlogger DEPS mp::live)
mp_fuzz(calibration DEPS mp::live)
mp_fuzz(config DEPS mp::core)

get_property(mp_fuzz_targets GLOBAL PROPERTY MP_FUZZ_TARGETS)
add_custom_target(fuzz_all DEPENDS ${mp_fuzz_targets})

# Writes the seeds of our own formats (make_corpus.sh); an ordinary program, not a fuzz target.
add_executable(fuzz_write_seeds write_seeds.cpp)
target_link_libraries(fuzz_write_seeds PRIVATE mp::live)
target_include_directories(fuzz_write_seeds PRIVATE ${PROJECT_SOURCE_DIR}/src)
set_target_properties(fuzz_write_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
mp_warnings(fuzz_write_seeds)
