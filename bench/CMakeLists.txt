# Micro benchmarks (Google Benchmark); pipeline figures come from `mobileposer bench`.

add_executable(mp_bench physics/physics_bench.cpp)
target_link_libraries(mp_bench PRIVATE mp::physics benchmark::benchmark benchmark::benchmark_main)
mp_warnings(mp_bench)
