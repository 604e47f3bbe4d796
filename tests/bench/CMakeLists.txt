# Benchmarks and evaluation programs (Google Benchmark).
