// Google Benchmark's main for the frame benchmarks (pipeline_bench, decode_bench), run as rivetd
// runs (core/util/memory_policy.h): freed frame buffers are reused, not faulted in anew.
#include <benchmark/benchmark.h>

#include "core/util/memory_policy.h"

int main(int argc, char** argv) {
  rivet::core::KeepFreedMemoryForReuse();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
