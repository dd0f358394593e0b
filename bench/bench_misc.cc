// MuJoCo (runner vs bare mj_step, off-screen frames), a measured FMA peak of one core, and
// heap allocations counted inside one solve and its stages.
#include <benchmark/benchmark.h>

#include <immintrin.h>

#include <cmath>
#include <vector>

#include "common.h"
#include "hyperfit/scheme/module/fit.h"
#include "hyperfit/scheme/segment.h"
#include "hyperfit/scheme/module/controller.h"
#include "hyperfit/scheme/module/wln.h"
#ifdef HYPERFIT_BENCH_HAVE_SIM
#include "hyperfit/sim/simulation.h"
#endif
#ifdef HYPERFIT_BENCH_HAVE_RENDER
#include "hyperfit/render/renderer.h"
#endif

namespace hyperfit::bench {
namespace {

using benchmark::Counter;

#ifdef HYPERFIT_BENCH_HAVE_SIM
constexpr double kSimSeconds = 0.5;  // simulated time per iteration (500 steps of 1 ms)

const SchemeResult& PaperSolution() {
  static const SchemeResult r = [] {
    const Problem& p = Paper(2);
    Scheme scheme(p.chain, PaperParams(Method::kModular, 2, 1));
    return scheme.Solve(p.curve, p.base);
  }();
  return r;
}

SimSpec BenchSim() {
  SimSpec sim = Paper(2).scenario.sim;
  sim.duration = kSimSeconds;
  sim.tip_targets.clear();
  return sim;
}

// the runner: hyperfit::Simulation::Run (servo command, divergence checks, logging every 10 steps)
void SimRunner(benchmark::State& state) {
  const Problem& p = Paper(2);
  double steps = 0;
  for (auto _ : state) {
    state.PauseTiming();
    Simulation sim(p.model.get(), p.chain, p.curve, PaperSolution(), BenchSim(), 8);
    state.ResumeTiming();
    const SimLog log = sim.Run();
    steps += static_cast<double>(log.steps);
  }
  state.counters["steps_per_s"] = Counter(steps, Counter::kIsRate);
  state.counters["nv"] = p.model->nv;
}

// a bare mj_step loop on the very model the runner steps (its copy: base moved to the solve's)
void BareMjStep(benchmark::State& state) {
  const Problem& p = Paper(2);
  Simulation sim(p.model.get(), p.chain, p.curve, PaperSolution(), BenchSim(), 8);
  const mjModel* m = sim.model();
  MjDataPtr d(mj_makeData(m));
  // the same constant servo targets for every actuator: the solved joint angles
  for (int a = 0; a < m->nu; ++a) {
    const int jnt = m->actuator_trnid[2 * a];
    for (int i = 0; i < p.chain.joints(); ++i)
      if (p.chain.qpos_adr(i) == m->jnt_qposadr[jnt]) d->ctrl[a] = PaperSolution().q[i];
  }
  const int steps = static_cast<int>(std::lround(kSimSeconds / m->opt.timestep));
  double total = 0;
  for (auto _ : state) {
    state.PauseTiming();
    mj_resetData(m, d.get());
    state.ResumeTiming();
    for (int s = 0; s < steps; ++s) mj_step(m, d.get());
    benchmark::DoNotOptimize(d->qpos[0]);
    total += steps;
  }
  state.counters["steps_per_s"] = Counter(total, Counter::kIsRate);
}

#endif  // HYPERFIT_BENCH_HAVE_SIM

#if defined(HYPERFIT_BENCH_HAVE_SIM) && defined(HYPERFIT_BENCH_HAVE_RENDER)
void RenderFrame(benchmark::State& state) {
  const Problem& p = Paper(2);
  const RenderSpec& rs = p.scenario.render;
  Simulation sim(p.model.get(), p.chain, p.curve, PaperSolution(), BenchSim(), 8);
  MjDataPtr d(mj_makeData(sim.model()));
  for (int i = 0; i < p.chain.joints(); ++i) d->qpos[p.chain.qpos_adr(i)] = PaperSolution().q[i];
  mj_forward(sim.model(), d.get());
  OffscreenRenderer renderer(sim.model(), rs.width, rs.height, 4000);
  CameraSpec cam;
  cam.name = rs.camera;
  cam.lookat = rs.lookat;
  cam.distance = rs.distance;
  cam.azimuth = rs.azimuth;
  cam.elevation = rs.elevation;
  double frames = 0;
  for (auto _ : state) {
    Image img = renderer.Render(d.get(), cam, {}, "bench");
    benchmark::DoNotOptimize(img);
    frames += 1;
  }
  state.counters["frames_per_s"] = Counter(frames, Counter::kIsRate);
  state.counters["width"] = rs.width;
  state.counters["height"] = rs.height;
}
#endif

// --- FMA peak of one core: independent accumulator chains, no memory traffic --------------
// a = a * x + y with x < 1 (converges, no denormals); flops = 2 per lane per FMA
__attribute__((target("avx512f"))) double Avx512(long n) {
  __m512d a[16];
  for (int j = 0; j < 16; ++j) a[j] = _mm512_set1_pd(1.0 + j);
  const __m512d x = _mm512_set1_pd(0.9999999), y = _mm512_set1_pd(1e-7);
  for (long i = 0; i < n; ++i)
    for (int j = 0; j < 16; ++j) a[j] = _mm512_fmadd_pd(a[j], x, y);
  __m512d s = a[0];
  for (int j = 1; j < 16; ++j) s = _mm512_add_pd(s, a[j]);
  alignas(64) double out[8];
  _mm512_store_pd(out, s);
  double t = 0;
  for (double x : out) t += x;
  return t;
}
__attribute__((target("avx2,fma"))) double Avx2(long n) {
  __m256d a[12];
  for (int j = 0; j < 12; ++j) a[j] = _mm256_set1_pd(1.0 + j);
  const __m256d x = _mm256_set1_pd(0.9999999), y = _mm256_set1_pd(1e-7);
  for (long i = 0; i < n; ++i)
    for (int j = 0; j < 12; ++j) a[j] = _mm256_fmadd_pd(a[j], x, y);
  __m256d s = a[0];
  for (int j = 1; j < 12; ++j) s = _mm256_add_pd(s, a[j]);
  alignas(32) double out[4];
  _mm256_store_pd(out, s);
  return out[0] + out[1] + out[2] + out[3];
}
__attribute__((target("fma"))) double ScalarFma(long n) {
  double a[12];
  for (int j = 0; j < 12; ++j) a[j] = 1.0 + j;
  for (long i = 0; i < n; ++i)
    for (int j = 0; j < 12; ++j) a[j] = std::fma(a[j], 0.9999999, 1e-7);
  double s = 0;
  for (int j = 0; j < 12; ++j) s += a[j];
  return s;
}
// what the default (x86-64 baseline) build can issue: SSE2, 2 lanes, separate mul and add
double Sse2MulAdd(long n) {
  __m128d a[12];
  for (int j = 0; j < 12; ++j) a[j] = _mm_set1_pd(1.0 + j);
  const __m128d x = _mm_set1_pd(0.9999999), y = _mm_set1_pd(1e-7);
  for (long i = 0; i < n; ++i)
    for (int j = 0; j < 12; ++j) a[j] = _mm_add_pd(_mm_mul_pd(a[j], x), y);
  __m128d s = a[0];
  for (int j = 1; j < 12; ++j) s = _mm_add_pd(s, a[j]);
  alignas(16) double out[2];
  _mm_store_pd(out, s);
  return out[0] + out[1];
}

void Peak(benchmark::State& state, int kind) {
  const long n = 1 << 20;
  double flops_per_iter = 0;
  switch (kind) {
    case 0: flops_per_iter = 16.0 * 8 * 2; break;
    case 1: flops_per_iter = 12.0 * 4 * 2; break;
    case 2: flops_per_iter = 12.0 * 2; break;
    default: flops_per_iter = 12.0 * 2 * 2; break;
  }
  if ((kind == 0 && !__builtin_cpu_supports("avx512f")) || (kind == 1 && !__builtin_cpu_supports("avx2")) ||
      ((kind == 1 || kind == 2) && !__builtin_cpu_supports("fma"))) {
    state.SkipWithError("instruction set not supported by this CPU");
    return;
  }
  double sink = 0, flops = 0;
  for (auto _ : state) {
    switch (kind) {
      case 0: sink += Avx512(n); break;
      case 1: sink += Avx2(n); break;
      case 2: sink += ScalarFma(n); break;
      default: sink += Sse2MulAdd(n); break;
    }
    flops += flops_per_iter * n;
  }
  benchmark::DoNotOptimize(sink);
  state.counters["flops_per_s"] = Counter(flops, Counter::kIsRate);
}

// --- allocations ---------------------------------------------------------------------------
void SetAllocCounters(benchmark::State& state, double news, double mallocs) {
  state.counters["news_per_call"] = Counter(news, Counter::kAvgIterations);
  state.counters["mallocs_per_call"] = Counter(mallocs, Counter::kAvgIterations);
}

template <typename F>
void CountAllocs(benchmark::State& state, F&& f) {
  f();  // warm-up: workspaces grow once
  double news = 0, mallocs = 0;
  for (auto _ : state) {
    const AllocCount a = Allocations();
    f();
    const AllocCount b = Allocations();
    news += static_cast<double>(b.news - a.news);
    mallocs += static_cast<double>(b.mallocs - a.mallocs);
  }
  SetAllocCounters(state, news, mallocs);
}

void AllocScheme(benchmark::State& state, Method method, int threads) {
  const Problem& p = Paper(2);
  Scheme scheme(p.chain, PaperParams(method, 2, threads));
  // the result is destroyed outside the counted region: only what Solve allocates counts
  std::vector<SchemeResult> keep(1);
  CountAllocs(state, [&] { keep[0] = scheme.Solve(p.curve, p.base); });
}

// the stages of one module controller, on module 2 of the paper's 2-D curve (Eq. 1's segment)
const ModuleTask& Task() {
  static const ModuleTask t = [] {
    const Problem& p = Paper(2);
    const SchemeParams sp = PaperParams(Method::kModular, 2, 1);
    const Segmentation seg = Segment(p.chain, p.curve, p.base, sp);
    const Scheme scheme(p.chain, sp);
    return MakeTask(p.chain, p.curve, seg, PaperJunctions(seg), 1, sp.module_joints, scheme.Settings());
  }();
  return t;
}

void AllocStage(benchmark::State& state, int stage) {
  const Problem& p = Paper(2);
  const ModuleTask& task = Task();
  const Chain& c = task.chain;
  const Backbone segment = task.stretch.Transformed(task.starts[0].frame.Inverse());
  const Pose target = task.starts[0].frame.Inverse() * task.ends[0].frame;
  const ModuleSettings& set = task.settings;
  GridFitter fitter;
  ModuleController mc;
  WlnSolver wln(c);
  ChainData data(c);
  ModuleVector q_fit(c.joints()), q(c.joints());
  fitter.Fit(c, segment, set.fit, q_fit.data());
  std::vector<ModuleSolution> keep(1);
  std::vector<Segmentation> keep_seg(1);
  switch (stage) {
    case 0:
      CountAllocs(state, [&] { keep_seg[0] = Segment(p.chain, p.curve, p.base, PaperParams(Method::kModular, 2, 1)); });
      break;
    case 1: CountAllocs(state, [&] { keep[0] = mc.Solve(task); }); break;
    case 2: CountAllocs(state, [&] { fitter.Fit(c, segment, set.fit, q_fit.data()); }); break;
    case 3:
      CountAllocs(state, [&] {
        q = q_fit;
        wln.Solve(c, target, set.wln, q_fit.data(), q.data());
      });
      break;
    case 4: CountAllocs(state, [&] { ForwardKinematics(c, Pose(), q_fit.data(), &data); }); break;
    case 5:
      CountAllocs(state, [&] { benchmark::DoNotOptimize(segment.Nearest(data.frames[3].p).distance); });
      break;
    default:
      CountAllocs(state, [&] { benchmark::DoNotOptimize(ShapeCost(c, Pose(), segment, 0, -1, q_fit.data(), &data)); });
      break;
  }
}

}  // namespace

void RegisterMiscBenchmarks() {
#ifdef HYPERFIT_BENCH_HAVE_SIM
  benchmark::RegisterBenchmark("mujoco/runner_step", SimRunner)->Unit(benchmark::kMillisecond)->UseRealTime();
  benchmark::RegisterBenchmark("mujoco/bare_mj_step", BareMjStep)->Unit(benchmark::kMillisecond)->UseRealTime();
#endif
#if defined(HYPERFIT_BENCH_HAVE_SIM) && defined(HYPERFIT_BENCH_HAVE_RENDER)
  benchmark::RegisterBenchmark("mujoco/offscreen_frame", RenderFrame)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->MinTime(0.5);
#endif
  const char* peaks[] = {"avx512_fma", "avx2_fma", "scalar_fma", "sse2_mul_add"};
  for (int kind = 0; kind < 4; ++kind)
    benchmark::RegisterBenchmark((std::string("peak/") + peaks[kind]).c_str(),
                                 [=](benchmark::State& s) { Peak(s, kind); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->MinTime(0.3);

  benchmark::RegisterBenchmark("alloc/solve/modular_serial",
                               [](benchmark::State& s) { AllocScheme(s, Method::kModular, 1); })
      ->Iterations(20);
  benchmark::RegisterBenchmark("alloc/solve/modular_parallel",
                               [](benchmark::State& s) { AllocScheme(s, Method::kModular, Cores()); })
      ->Iterations(20);
  benchmark::RegisterBenchmark("alloc/solve/single", [](benchmark::State& s) { AllocScheme(s, Method::kSingle, 1); })
      ->Iterations(20);
  const char* stages[] = {"segment", "module_controller", "grid_fit", "wln", "forward_kinematics", "nearest",
                          "shape_cost"};
  for (int st = 0; st < 7; ++st)
    benchmark::RegisterBenchmark((std::string("alloc/stage/") + stages[st]).c_str(),
                                 [=](benchmark::State& s) { AllocStage(s, st); })
        ->Iterations(20);
}

}  // namespace hyperfit::bench
