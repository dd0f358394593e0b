// Control ticks on a moving curve (Scheme::Track, warm-started from the previous tick) beside a
// cold solve (Scheme::Solve) of the same curves, on generated snakes of 24..384 joints.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common.h"
#include "hyperfit/control/controller.h"

namespace hyperfit::bench {
namespace {

// The moving curve: the scaling benchmark's helix (radius 6) whose pitch breathes between 3
// and 5 at 0.25 Hz, sampled at a 200 Hz control rate; one full period of ticks.
constexpr double kRateHz = 200;
constexpr double kBreathHz = 0.25;
constexpr int kTicks = static_cast<int>(kRateHz / kBreathHz);

const std::vector<Backbone>& MovingHelix(int joints) {
  static std::map<int, std::vector<Backbone>> cache;
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  std::vector<Backbone>& curves = cache[joints];
  if (curves.empty()) {
    const Problem& p = HelixSnake(joints);
    const double length = p.curve.length();
    for (int i = 0; i < kTicks; ++i) {
      const double pitch = 4 + std::sin(2 * M_PI * kBreathHz * i / kRateHz);
      const double turns = length / std::hypot(2 * M_PI * 6, pitch);
      curves.push_back(HelixBackbone(6, pitch, turns, Eigen::Vector3d::Zero(), 0.02));
    }
  }
  return curves;
}

// the helix's base pose at the start of curve c (the same for every tick: the base is fixed)
Pose BaseOf(const Backbone& c) {
  Pose X;
  X.p = c.point(0);
  X.R = MinimalRotation(Eigen::Vector3d::UnitX(), c.tangent(0));
  return X;
}

void Ticks(benchmark::State& state, int joints, int threads, bool warm) {
  const Problem& p = HelixSnake(joints);
  const std::vector<Backbone>& curves = MovingHelix(joints);
  SchemeParams sp = PaperParams(Method::kModular, 2, threads);
  sp.base_roll = false;  // the base is bolted down: the ticks keep its pose
  Scheme scheme(p.chain, sp);
  const Pose base = BaseOf(curves[0]);
  SchemeResult r = scheme.Solve(curves[0], base);
  size_t i = 0;
  double rechosen = 0, met = 0, rms = 0, ticks = 0, main_cpu = 0, max_module = 0, modules_wall = 0;
  for (auto _ : state) {
    const Backbone& c = curves[++i % curves.size()];
    r = warm ? scheme.Track(c, base, r) : scheme.Solve(c, base);
    benchmark::DoNotOptimize(r.q.data());
    rechosen += r.rechosen;
    met += r.all_met;
    rms += ModuleShapeRms(r);
    main_cpu += r.load.main.cpu_seconds;
    modules_wall += r.solve_seconds;
    double mc = 0;
    for (const Load& l : r.load.modules) mc = std::max(mc, l.cpu_seconds);
    max_module += mc;
    ++ticks;
  }
  state.counters["joints"] = joints;
  state.counters["threads"] = threads;
  state.counters["ticks_per_s"] = benchmark::Counter(ticks, benchmark::Counter::kIsRate);
  state.counters["rechosen"] = rechosen / ticks;
  state.counters["all_met"] = met / ticks;
  state.counters["module_rms"] = rms / ticks;  // the modules' own measure: a tick has no curve metrics
  state.counters["main_cpu_s"] = main_cpu / ticks;
  state.counters["max_module_s"] = max_module / ticks;
  state.counters["modules_wall_s"] = modules_wall / ticks;  // the module controllers' part of a tick, wall
}

// the q-quantile of `v` (sorted in place)
double Quantile(std::vector<double>& v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

// hyperfit::Controller's ticks: a bounded warm solve each, the planner thread beside. The
// counters give the distribution of the ticks' own times as fractions of the control period and
// the heap allocations of a bounded warm tick (Scheme::Track with TickWork::kBounded, measured
// on its own: the planner thread's solves allocate and the counters are the process's).
void ControllerTicks(benchmark::State& state, Method method, int joints, int threads) {
  const Problem& p = HelixSnake(joints);
  const std::vector<Backbone>& curves = MovingHelix(joints);
  SchemeParams sp = PaperParams(method, 2, threads);
  sp.base_roll = false;
  Scheme scheme(p.chain, sp);
  const Pose base = BaseOf(curves[0]);
  ControllerParams cp;
  cp.period = 1 / kRateHz;
  cp.replan_ticks = DefaultReplanTicks(cp.period);
  Controller controller(&scheme, cp, scheme.Solve(curves[0], base));
  std::vector<double> fractions;
  fractions.reserve(static_cast<size_t>(state.max_iterations));
  size_t i = 0;
  for (auto _ : state) {
    const ControlStep& step = controller.Tick(curves[++i % curves.size()], base);
    benchmark::DoNotOptimize(step.q.data());
    fractions.push_back(step.tick_seconds / cp.period);
  }
  // the bounded warm tick's allocations, from the controller's last solution
  SchemeResult r = controller.solution();
  long allocs = 0;
  for (int k = 0; k < 20; ++k) {
    const AllocCount a = Allocations();
    r = scheme.Track(curves[++i % curves.size()], base, r, TickWork::kBounded);
    const AllocCount b = Allocations();
    allocs += b.mallocs - a.mallocs;
  }
  state.counters["joints"] = joints;
  state.counters["threads"] = threads;
  state.counters["plans"] = controller.plans();
  state.counters["p50"] = Quantile(fractions, 0.5);
  state.counters["p99"] = Quantile(fractions, 0.99);
  state.counters["p999"] = Quantile(fractions, 0.999);
  state.counters["max"] = fractions.empty() ? 0 : fractions.back();
  state.counters["allocs_per_tick"] = Allocations().mallocs < 0 ? -1 : allocs / 20.0;
}

}  // namespace

void RegisterTrackBenchmarks() {
  for (Method method : {Method::kWholeBody, Method::kModular})
    for (int n : {24, 96}) {
      const std::string name = std::string("controller/") + ToString(method) + "/joints:" + std::to_string(n) +
                               "/threads:" + std::to_string(Cores());
      auto* b = benchmark::RegisterBenchmark(name.c_str(),
                                             [=](benchmark::State& s) { ControllerTicks(s, method, n, Cores()); });
      b->Unit(benchmark::kMicrosecond)->UseRealTime()->Iterations(2 * kTicks);
    }
  for (int n : {24, 48, 96, 192, 384})
    for (int threads : {1, Cores()}) {
      for (bool warm : {true, false}) {
        if (!warm && threads > 1) continue;  // the cold solve: the reference, one thread
        const std::string name = "track/joints:" + std::to_string(n) + (warm ? "/warm" : "/cold") +
                                 "/threads:" + std::to_string(threads);
        auto* b = benchmark::RegisterBenchmark(name.c_str(),
                                               [=](benchmark::State& s) { Ticks(s, n, threads, warm); });
        b->Unit(benchmark::kMicrosecond)->UseRealTime();
      }
      if (Cores() == 1) break;
    }
}

}  // namespace hyperfit::bench
