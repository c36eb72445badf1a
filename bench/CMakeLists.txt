# Micro benchmarks (Google Benchmark); pipeline figures come from `mobileposer bench`.
