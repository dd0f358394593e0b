// hyperfit_bench: the paper's computational-load claims (section 3.5, Eq. 13), measured.
// scripts/bench.sh runs it and writes docs/performance.md from its JSON output.
#include <benchmark/benchmark.h>

#include "common.h"
#include "model/mujoco_util.h"

namespace hf::bench {
void RegisterSchemeBenchmarks();
void RegisterWlnBenchmarks();
void RegisterMiscBenchmarks();
void RegisterTrackBenchmarks();
}  // namespace hf::bench

int main(int argc, char** argv) {
  hf::InstallMujocoHandlers();
  hf::bench::RegisterSchemeBenchmarks();
  hf::bench::RegisterWlnBenchmarks();
  hf::bench::RegisterMiscBenchmarks();
  hf::bench::RegisterTrackBenchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::AddCustomContext("hardware_threads", std::to_string(hf::bench::Cores()));
  benchmark::AddCustomContext("mujoco_version", std::to_string(mj_version()));
  benchmark::AddCustomContext("concat_check", std::to_string(hf::bench::CheckConcat()));
#ifdef HYPERFIT_BENCH_HAVE_RENDER
  benchmark::AddCustomContext("render", "built");
#else
  benchmark::AddCustomContext("render", "not built");
#endif
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
