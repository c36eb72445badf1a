# The figures of `mobileposer bench <what>` (library mp::bench, which the CLI links, so it is built
# in every configuration): one folder per room timed, bench/<room>/bench_<what>.{h,cpp}, and the
# shared report (report.h). Includes are rooted at the source tree: "bench/infer/bench_infer.h".
mp_library(bench
  SOURCES report.cpp data/bench_synth.cpp train/bench_train.cpp infer/bench_infer.cpp
          physics/bench_physics.cpp live/bench_live.cpp export/bench_export.cpp
  DEPS mp::data mp::motion mp::train mp::infer mp::physics mp::live mp::export)
target_include_directories(mp_bench PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
mp_use_torch_pch(mp_bench)

# Micro benchmarks (Google Benchmark, optional: MP_BUILD_BENCH and the package found).
if(MP_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_executable(mp_micro_bench physics/physics_bench.cpp)
    target_link_libraries(mp_micro_bench PRIVATE mp::physics benchmark::benchmark
                                                 benchmark::benchmark_main)
    mp_warnings(mp_micro_bench)
  endif()
endif()
