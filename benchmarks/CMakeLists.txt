# Google Benchmark timing of the lifted solves; results under results/.
find_package(benchmark REQUIRED)
