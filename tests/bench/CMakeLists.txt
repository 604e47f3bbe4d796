# Benchmarks and evaluation programs (Google Benchmark); `make bench` runs them.
rivet_add_benchmark(sim_bench SRCS sim_bench.cc DEPS rivet_sim)
