# Google Benchmark binaries (the benchmark suite itself is issue "Benchmarks": not written yet).
find_package(benchmark REQUIRED)
