// guff_bench: every Guff benchmark in one binary. Run it from a Release build:
//   build/release/bin/guff_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <vector>

#include "workload.h"

namespace guff::bench {
void register_job_benchmarks(std::vector<Workload>& storage);
void register_parse_benchmarks();
void register_tuning_benchmarks();
void register_world_benchmarks();
void register_wire_benchmarks();
}  // namespace guff::bench

int main(int argc, char** argv) {
  std::vector<guff::bench::Workload> workloads;
  workloads.reserve(8);  // register_job_benchmarks keeps pointers into this vector
  guff::bench::register_job_benchmarks(workloads);
  guff::bench::register_parse_benchmarks();
  guff::bench::register_tuning_benchmarks();
  guff::bench::register_world_benchmarks();
  guff::bench::register_wire_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
