// hyperfit_bench: the paper's computational-load claims (section 3.5, Eq. 13), measured.
// scripts/bench.sh runs it and writes docs/performance.md from its JSON output.
#include <benchmark/benchmark.h>

#include "common.h"
#include "hyperfit/model/mujoco_util.h"

namespace hyperfit::bench {
void RegisterSchemeBenchmarks();
void RegisterWlnBenchmarks();
void RegisterMiscBenchmarks();
void RegisterTrackBenchmarks();
}  // namespace hyperfit::bench

int main(int argc, char** argv) {
  hyperfit::InstallMujocoHandlers();
  hyperfit::bench::RegisterSchemeBenchmarks();
  hyperfit::bench::RegisterWlnBenchmarks();
  hyperfit::bench::RegisterMiscBenchmarks();
  hyperfit::bench::RegisterTrackBenchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::AddCustomContext("hardware_threads", std::to_string(hyperfit::bench::Cores()));
  benchmark::AddCustomContext("mujoco_version", std::to_string(mj_version()));
  benchmark::AddCustomContext("concat_check", std::to_string(hyperfit::bench::CheckConcat()));
#ifdef HYPERFIT_BENCH_HAVE_RENDER
  benchmark::AddCustomContext("render", "built");
#else
  benchmark::AddCustomContext("render", "not built");
#endif
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
