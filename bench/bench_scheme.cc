// The grid fit (Eqs. 2-3) and the whole scheme (Scheme::Solve), on the paper curves and on
// generated snakes of 24..384 joints.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <string>
#include <vector>

#include "common.h"
#include "hyperfit/scheme/module/fit.h"
#include "hyperfit/scheme/segment.h"

namespace hyperfit::bench {
namespace {

using benchmark::Counter;

// the compared variants of the scheme
struct Variant {
  const char* name;
  Method method;
  int threads;
};
std::vector<Variant> Variants() {
  return {Variant{"modular_serial", Method::kModular, 1}, Variant{"modular_parallel", Method::kModular, Cores()},
          Variant{"wholebody_serial", Method::kWholeBody, 1}, Variant{"wholebody_parallel", Method::kWholeBody, Cores()},
          Variant{"single", Method::kSingle, 1}};
}

// --- fit of one module ---------------------------------------------------------------------
// module 1 of the paper's 2-D curve (its segment in its own base frame), k joints at a time,
// grid step in tenths of a degree; prune = 0: every grid combination (Eq. 13's count)
void FitModule(benchmark::State& state, int k, int step_tenths, bool prune) {
  const Problem& p = Paper(2);
  const SchemeParams sp = PaperParams(Method::kModular, k, 1);
  const Segmentation seg = Segment(p.chain, p.curve, p.base, sp);
  const Chain chain = p.chain.Sub(0, 8);
  const Backbone segment = p.curve.Slice(0, seg.end_index[0]).Transformed(seg.frames[0].Inverse());
  FitParams fp = sp.fit;
  fp.step = step_tenths * 0.1 * kDeg;
  fp.prune = prune;
  GridFitter fitter;
  ModuleVector q(chain.joints());
  FitStats fs = fitter.Fit(chain, segment, fp, q.data());
  double evals = 0, tests = 0, bounds = 0;
  for (auto _ : state) {
    fs = fitter.Fit(chain, segment, fp, q.data());
    benchmark::DoNotOptimize(q.data());
    evals += static_cast<double>(fs.evaluations);
    tests += static_cast<double>(fs.distance_tests);
    bounds += static_cast<double>(fs.bound_tests);
  }
  const int nq = static_cast<int>(std::floor((fp.q_max - fp.q_min) / fp.step + 1e-9)) + 1;
  state.counters["k"] = k;
  state.counters["n_q"] = nq;
  state.counters["prune"] = prune;
  state.counters["windows"] = fs.windows;
  state.counters["evals_per_fit"] = Counter(evals, Counter::kAvgIterations);
  state.counters["evals_per_s"] = Counter(evals, Counter::kIsRate);
  state.counters["dist_tests_per_fit"] = Counter(tests, Counter::kAvgIterations);
  // flops actually executed by the kernel: 18 per link-end transform (3x3 * 3 + 3),
  // 20 per point-segment distance test, 8 per chunk bounding-ball test (see GridFitter::Dist2)
  state.counters["bound_tests_per_fit"] = Counter(bounds, Counter::kAvgIterations);
  state.counters["kernel_flops_per_s"] = Counter(18 * evals + 20 * tests + 8 * bounds, Counter::kIsRate);
  state.counters["cost"] = fs.cost;
}

// --- the whole scheme ----------------------------------------------------------------------
void SolveScheme(benchmark::State& state, const Problem& p, const SchemeParams& params) {
  Scheme scheme(p.chain, params);
  SchemeResult r = scheme.Solve(p.curve, p.base);  // warm-up: workspaces grow once
  // per solve: the largest module controller's CPU time and evaluations, their sums, the main
  // controller's, and the stages' wall times
  double max_module = 0, cpu = 0, main_cpu = 0, survey = 0, solve = 0, repair = 0, evals = 0, max_evals = 0;
  for (auto _ : state) {
    r = scheme.Solve(p.curve, p.base);
    benchmark::DoNotOptimize(r.q.data());
    double mc = 0, me = 0;
    for (const Load& l : r.load.modules) {
      mc = std::max(mc, l.cpu_seconds);
      me = std::max(me, static_cast<double>(l.evaluations));
      cpu += l.cpu_seconds;
      evals += static_cast<double>(l.evaluations);
    }
    max_module += mc;
    max_evals += me;
    main_cpu += r.load.main.cpu_seconds;
    survey += r.survey_seconds;
    solve += r.solve_seconds;
    repair += r.repair_seconds;
  }
  state.counters["joints"] = p.chain.joints();
  state.counters["modules"] = static_cast<double>(r.modules.size());
  state.counters["module_joints"] = params.module_joints;
  state.counters["k"] = params.fit.k;
  state.counters["threads"] = params.method == Method::kSingle ? 1 : params.threads;
  state.counters["max_module_s"] = Counter(max_module, Counter::kAvgIterations);
  state.counters["cpu_s"] = Counter(cpu, Counter::kAvgIterations);
  state.counters["main_cpu_s"] = Counter(main_cpu, Counter::kAvgIterations);
  state.counters["survey_s"] = Counter(survey, Counter::kAvgIterations);
  state.counters["solve_s"] = Counter(solve, Counter::kAvgIterations);
  state.counters["repair_s"] = Counter(repair, Counter::kAvgIterations);
  state.counters["evals"] = Counter(evals, Counter::kAvgIterations);
  state.counters["max_module_evals"] = Counter(max_evals, Counter::kAvgIterations);
  state.counters["repaired"] = r.repaired;
  state.counters["all_met"] = r.all_met;
  state.counters["shape_rms"] = r.shape.rms;
  state.counters["tip_error"] = r.tip_error;
}

// What Method::kSingle's one controller does (one grid fit of every joint along the covered
// curve, in the robot's base frame), called directly: Scheme::Solve's single method holds the
// whole robot in a fixed-capacity ModuleVector and cannot run beyond kMaxModuleJoints joints.
void SingleFit(benchmark::State& state, const Problem& p, int k) {
  const SchemeParams sp = PaperParams(Method::kSingle, k, 1);
  const Segmentation seg = Segment(p.chain, p.curve, p.base, sp);
  const int n = p.chain.joints();
  const int last = std::min(p.curve.size() - 1, p.curve.IndexAtArc(p.chain.length()) + 1);
  const Backbone whole = p.curve.Slice(0, last).Transformed(seg.frames[0].Inverse());
  const Chain chain = p.chain.Sub(0, n);
  GridFitter fitter;
  std::vector<double> q(n);
  FitStats fs = fitter.Fit(chain, whole, sp.fit, q.data());
  double evals = 0;
  for (auto _ : state) {
    fs = fitter.Fit(chain, whole, sp.fit, q.data());
    benchmark::DoNotOptimize(q.data());
    evals += static_cast<double>(fs.evaluations);
  }
  state.counters["joints"] = n;
  state.counters["k"] = k;
  state.counters["evals"] = Counter(evals, Counter::kAvgIterations);
}

// fit vs k and grid step (5 deg is the paper's; 10 and 2.5 bracket it), and exhaustive (no
// branch-and-bound): the operation count of Eq. 13
void RegisterFits() {
  for (int k = 1; k <= 4; ++k) {
    for (int step : {100, 50, 25}) {
      if (k == 4 && step == 25) continue;  // minutes per fit
      auto* b = benchmark::RegisterBenchmark(("fit/prune/k:" + std::to_string(k) + "/step:" + std::to_string(step)).c_str(),
                                             [=](benchmark::State& s) { FitModule(s, k, step, true); });
      b->Unit(benchmark::kMicrosecond)->UseRealTime();
      if (k == 4) b->MinTime(0.3);
    }
  }
  for (int k = 1; k <= 4; ++k) {
    const int step = k == 4 ? 100 : 50;
    auto* b = benchmark::RegisterBenchmark(("fit/exhaustive/k:" + std::to_string(k) + "/step:" + std::to_string(step)).c_str(),
                                           [=](benchmark::State& s) { FitModule(s, k, step, false); });
    b->Unit(benchmark::kMicrosecond)->UseRealTime();
    if (k >= 3) b->MinTime(0.3);
  }
}

// the scheme on the paper curves: modular and whole-body serial / parallel (threads = cores),
// single
void RegisterPaperSolves() {
  for (int curve : {2, 3}) {
    for (int k = 1; k <= 3; ++k) {
      for (const Variant& v : Variants()) {
        const std::string name = "scheme/" + std::to_string(curve) + "d/" + v.name + "/k:" + std::to_string(k);
        auto* b = benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& s) {
          SolveScheme(s, Paper(curve), PaperParams(v.method, k, v.threads));
        });
        b->Unit(benchmark::kMicrosecond)->UseRealTime();
      }
    }
  }
}

// the target "within 2x of the plain modular scheme": the shipped fixed-junction scheme
// (planned junctions, extra starts) side by side with the plain scheme (Eq. 1's junctions, one
// start per module) and with each addition alone, serial, k = 2
void RegisterPlainModular() {
  struct Plain {
    const char* name;
    bool candidates;
    int starts;
  };
  for (int curve : {2, 3}) {
    for (const Plain& v : {Plain{"modular_plain", false, 0}, Plain{"modular_candidates_one_start", true, 0},
                           Plain{"modular_eq1_junctions", false, -1}}) {
      const std::string name = "scheme/" + std::to_string(curve) + "d/" + v.name + "/k:2";
      auto* b = benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& s) {
        SchemeParams sp = PaperParams(Method::kModular, 2, 1);
        if (!v.candidates) UseEquationOneJunctions(&sp);
        if (v.starts >= 0) sp.refine.starts = v.starts;
        SolveScheme(s, Paper(curve), sp);
      });
      b->Unit(benchmark::kMicrosecond)->UseRealTime();
    }
  }
}

// scaling in the number of joints (8-joint modules, helix of the robot's length, k = 2), and
// module size at 24 joints (paper 2-D curve, k = 2, one thread)
void RegisterScaling() {
  for (int n : {24, 48, 96, 192, 384}) {
    for (const Variant& v : Variants()) {
      if (v.method == Method::kSingle && n > kMaxModuleJoints) continue;  // see SingleFit
      const std::string name = std::string("scale/joints:") + std::to_string(n) + "/" + v.name;
      auto* b = benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& s) {
        SolveScheme(s, HelixSnake(n), PaperParams(v.method, 2, v.threads));
      });
      b->Unit(benchmark::kMillisecond)->UseRealTime();
    }
  }
  for (int n : {24, 48, 96, 192, 384}) {
    auto* b = benchmark::RegisterBenchmark(("scale/joints:" + std::to_string(n) + "/single_fit").c_str(),
                                           [=](benchmark::State& s) { SingleFit(s, HelixSnake(n), 2); });
    b->Unit(benchmark::kMillisecond)->UseRealTime();
  }
  for (int nm : {8, 12, 24}) {
    auto* b = benchmark::RegisterBenchmark(("module_size/2d/joints:" + std::to_string(nm)).c_str(),
                                           [=](benchmark::State& s) {
                                             SolveScheme(s, Paper(2), PaperParams(Method::kModular, 2, 1, nm));
                                           });
    b->Unit(benchmark::kMicrosecond)->UseRealTime();
  }
}

}  // namespace

void RegisterSchemeBenchmarks() {
  RegisterFits();
  RegisterPaperSolves();
  RegisterPlainModular();
  RegisterScaling();
}

}  // namespace hyperfit::bench
