// The whole-body shape solver (multiple shooting over the modules): robot-made curves, the
// paper's curves, determinism, joint limits, control ticks.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "hyperfit/io/scenario.h"
#include "hyperfit/scheme/scheme.h"
#include "hyperfit/scheme/wholebody/solver.h"
#include "test_util.h"

namespace hyperfit {
namespace {

using wholebody::Start;
using wholebody::WholeBodyParams;
using wholebody::WholeBodyResult;
using wholebody::WholeBodySolver;

constexpr int kSpanSamples = 60;  // Catmull-Rom samples per link: spacing ~0.025 < epsilon

// a uniform Catmull-Rom spline through `p` (end tangents by reflection), every p[i] a sample
Backbone CatmullRom(const std::vector<Eigen::Vector3d>& p) {
  const int n = static_cast<int>(p.size());
  auto at = [&](int i) { return i < 0 ? Eigen::Vector3d(2 * p[0] - p[1]) : i >= n ? Eigen::Vector3d(2 * p[n - 1] - p[n - 2]) : p[i]; };
  std::vector<Eigen::Vector3d> out{p[0]};
  for (int i = 0; i + 1 < n; ++i) {
    const Eigen::Vector3d a = at(i - 1), b = at(i), c = at(i + 1), d = at(i + 2);
    for (int k = 1; k <= kSpanSamples; ++k) {
      const double t = static_cast<double>(k) / kSpanSamples, t2 = t * t, t3 = t2 * t;
      out.push_back(0.5 * (2 * b + (c - a) * t + (2 * a - 5 * b + 4 * c - d) * t2 + (3 * b - a - 3 * c + d) * t3));
    }
  }
  return Backbone::FromPoints(std::move(out));
}

// a robot-made curve: the spline through the link ends of a random configuration
struct RobotCurve {
  std::vector<double> q;
  Backbone curve;
};

RobotCurve MakeRobotCurve(const Chain& chain, std::mt19937& rng, double amplitude) {
  RobotCurve rc;
  std::uniform_real_distribution<double> u(-amplitude, amplitude);
  for (int i = 0; i < chain.joints(); ++i) rc.q.push_back(u(rng));
  ChainData d(chain);
  ForwardKinematics(chain, chain.model_base(), rc.q.data(), &d);
  std::vector<Eigen::Vector3d> pts;
  for (const Pose& f : d.frames) pts.push_back(f.p);
  rc.curve = CatmullRom(pts);
  return rc;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// the project's shape RMS of an answer: its link ends to the curve up to the tip's arc
double Rms(const Chain& chain, const WholeBodyResult& r, const Backbone& curve) {
  return MeasureShape(chain, r.base, r.q.data(), curve, curve.length(), r.links, false).rms;
}

// the answer is a robot: within the limits, the tip on the curve, the junctions module ends
void ExpectSound(const Chain& chain, const WholeBodyResult& r, int nm) {
  for (int i = 0; i < chain.joints(); ++i) {
    EXPECT_GE(r.q[i], chain.lower(i)) << "joint " << i;
    EXPECT_LE(r.q[i], chain.upper(i)) << "joint " << i;
  }
  EXPECT_LE(r.tip_distance, 1e-6);
  for (int j = 0; j + 1 < static_cast<int>(r.junctions.size()); ++j) {
    const Chain sub = chain.Sub(j * nm, nm);
    ChainData d(sub);
    ForwardKinematics(sub, r.junctions[j], r.q.data() + j * nm, &d);
    EXPECT_LE((d.frames.back().p - r.junctions[j + 1].p).norm(), 1e-9) << "junction " << j + 1;
    EXPECT_LE(RotationAngle(d.frames.back().R, r.junctions[j + 1].R), 1e-9) << "junction " << j + 1;
  }
  EXPECT_LE(r.node_gap, 1e-9);
}

struct Figures {
  std::vector<double> rms, seconds, main_share, imbalance;
  int stalled = 0;  // solves whose rounds left a gap between nodes
  double worst() const { return *std::max_element(rms.begin(), rms.end()); }
};

void AddLoad(const WholeBodyResult& r, Figures* f) {
  double sum = 0, top = 0;
  for (const Load& l : r.modules) {
    sum += l.cpu_seconds;
    top = std::max(top, l.cpu_seconds);
  }
  f->main_share.push_back(r.main.cpu_seconds / (r.main.cpu_seconds + sum));
  f->imbalance.push_back(top / (sum / r.modules.size()));
}

Figures RobotMade(int curves, double amplitude_deg, const WholeBodyParams& wp, std::vector<double>* default_rms) {
  const Chain chain = test::Snake24();
  WholeBodySolver solver(chain, wp);
  std::mt19937 rng(17 + static_cast<int>(amplitude_deg));
  Figures f;
  for (int c = 0; c < curves; ++c) {
    const RobotCurve rc = MakeRobotCurve(chain, rng, amplitude_deg * kDeg);
    const WholeBodyResult r = solver.Solve(rc.curve, chain.model_base());
    // the module fits alone stall in a wrong basin on some curves (why the default takes the
    // better of two starts): counted, not a failure of that comparison start
    if (wp.start == Start::kModuleFits && r.node_gap > 1e-9) {
      ++f.stalled;
    } else {
      ExpectSound(chain, r, wp.module_joints);
    }
    f.rms.push_back(Rms(chain, r, rc.curve));
    f.seconds.push_back(r.seconds);
    AddLoad(r, &f);
    if (default_rms) {
      Scheme scheme(chain, test::BoltedParams(1));
      SchemeResult d = scheme.Solve(rc.curve, chain.model_base());
      default_rms->push_back(MeasureShape(chain, d.base, d.q.data(), rc.curve, rc.curve.length(), r.links, false).rms);
    }
  }
  return f;
}

TEST(WholeBody, RobotMadeCurvesReachTheirOwnShape) {
  // the robot's own configuration is the optimum (RMS 0): 10 curves per amplitude
  for (const double amp : {10.0, 25.0, 45.0}) {
    const Figures f = RobotMade(10, amp, WholeBodyParams{}, nullptr);
    EXPECT_LE(Median(f.rms), 0.01) << amp << " deg";
    EXPECT_LE(f.worst(), 0.05) << amp << " deg";
  }
}

TEST(WholeBody, ShortCurveHoldsTheUncoveredJointsStraight) {
  // the spline through the first 14 link ends: module 1 is partial (6 joints covered), module 2
  // uncovered; the robot's own first 14 joints are the optimum, the tip pinned at the curve end
  const Chain chain = test::Snake24();
  std::mt19937 rng(3);
  for (int c = 0; c < 5; ++c) {
    RobotCurve rc = MakeRobotCurve(chain, rng, 25 * kDeg);
    ChainData d(chain);
    ForwardKinematics(chain, chain.model_base(), rc.q.data(), &d);
    std::vector<Eigen::Vector3d> pts;
    for (int i = 0; i <= 14; ++i) pts.push_back(d.frames[i].p);
    const Backbone curve = CatmullRom(pts);
    WholeBodySolver solver(chain, WholeBodyParams{});
    const WholeBodyResult r = solver.Solve(curve, chain.model_base());
    EXPECT_EQ(r.moving, 2);
    EXPECT_EQ(r.links, 14);
    for (int i = 14; i < chain.joints(); ++i) EXPECT_EQ(r.q[i], 0.0) << "joint " << i;
    EXPECT_LE(Rms(chain, r, curve), 1e-6) << "curve " << c;
    ExpectSound(chain, r, 8);
    ForwardKinematics(chain, chain.model_base(), r.q.data(), &d);
    EXPECT_LE((d.frames[14].p - curve.point(curve.size() - 1)).norm(), 1e-6) << "curve " << c;
  }
}

struct PaperCase {
  Chain chain;
  Backbone curve;
  Pose base;
};

PaperCase Paper(const std::string& name) {
  const Scenario s = LoadScenario(test::Source("scenarios/" + name + ".yaml"));
  static MjModelPtr m2, m3;
  MjModelPtr& m = name == "paper_2d" ? m2 : m3;
  if (!m) m = LoadModel(s.model);
  PaperCase p{Chain::FromModel(m.get(), s.model), BuildCurve(s), Pose()};
  p.base = BuildBase(s, p.curve, p.chain.model_base());
  return p;
}

TEST(WholeBody, PaperCurvesBeatTheBar) {
  for (const auto& [name, bar] : {std::pair<std::string, double>{"paper_2d", 0.078}, {"paper_3d", 0.165}}) {
    const PaperCase p = Paper(name);
    WholeBodySolver solver(p.chain, WholeBodyParams{});
    const WholeBodyResult r = solver.Solve(p.curve, p.base);
    ExpectSound(p.chain, r, 8);
    EXPECT_LE(Rms(p.chain, r, p.curve), bar) << name;
  }
}

TEST(WholeBody, ThreadCountDoesNotChangeTheAnswer) {
  const PaperCase p = Paper("paper_3d");
  WholeBodyParams a, b;
  a.threads = 1;
  b.threads = 2;
  a.start = b.start = Start::kBest;
  const WholeBodyResult ra = WholeBodySolver(p.chain, a).Solve(p.curve, p.base);
  const WholeBodyResult rb = WholeBodySolver(p.chain, b).Solve(p.curve, p.base);
  EXPECT_EQ(ra.q, rb.q);
  EXPECT_EQ(ra.iterations, rb.iterations);
}

TEST(WholeBody, TicksStayNearAndOnTheCurve) {
  // the paper's 3-D curve swaying at 200 Hz: each tick a few rounds from the last answer
  const PaperCase p = Paper("paper_3d");
  WholeBodySolver solver(p.chain, WholeBodyParams{});
  WholeBodyResult r = solver.Solve(test::SwayingCurve(0), p.base);
  for (int tick = 1; tick <= 20; ++tick) {
    const Backbone curve = test::SwayingCurve(tick);
    const std::vector<double> before = r.q;
    solver.Track(curve, p.base, 3, 1e-3, &r);
    double change = 0;
    for (size_t i = 0; i < r.q.size(); ++i) change = std::max(change, std::abs(r.q[i] - before[i]));
    EXPECT_LE(change, 5 * kDeg) << "tick " << tick;
    EXPECT_LE(r.tip_distance, 1e-6) << "tick " << tick;
    const WholeBodyResult cold = WholeBodySolver(p.chain, WholeBodyParams{}).Solve(curve, p.base);
    EXPECT_LE(r.rms, cold.rms + 0.02) << "tick " << tick;
  }
}

// the main's and a module's work per round without the thread clock's overhead (about a
// microsecond a reading here): many rounds of each at the paper 3-D curve's answer
void ReportRoundCosts(const PaperCase& p, const WholeBodyResult& r) {
  using wholebody::ModuleModel;
  using wholebody::ShootingModule;
  using wholebody::ShootingState;
  using wholebody::ShootingTask;
  std::vector<ShootingTask> tasks;
  std::vector<ShootingModule> modules;
  for (int j = 0; j < r.moving; ++j) {
    ShootingTask t;
    t.index = j;
    t.chain = p.chain.Sub(8 * j, 8);
    t.active = 8;
    t.last = j + 1 == r.moving;
    tasks.push_back(t);
    modules.emplace_back(t);
  }
  std::vector<ShootingState> states = r.states;
  std::vector<ModuleModel> models(r.moving);
  constexpr int kRounds = 20000;
  auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kRounds; ++i)
    for (int j = 0; j < r.moving; ++j) modules[j].Linearise(p.curve, &states[j], &models[j]);
  const double module_us = 1e6 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / kRounds / r.moving;
  // the modules' backward steps (each condenses its joints) and the main's forward pass
  wholebody::RiccatiStep step;
  step.modules.resize(r.moving);
  const int M = r.moving;
  auto backward = [&] {
    for (int j = M - 1; j >= 0; --j)
      wholebody::Condense(tasks[j], models[j], states[j], j + 1 < M ? &step.modules[j + 1].start : nullptr, 1e-8,
                          &step.modules[j]);
  };
  t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kRounds; ++i) backward();
  const double condense_us = 1e6 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / kRounds / M;
  t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kRounds; ++i) wholebody::Forward(models, &step);
  const double main_us = 1e6 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / kRounds;
  const double module_round = M * (module_us + condense_us);
  std::printf("per round: a module's model %.2f us and backward step %.2f us, the main's forward pass %.2f us "
              "(%d modules): main %.1f%% of a round\n",
              module_us, condense_us, main_us, M, 100 * main_us / (main_us + module_round));
}

constexpr int kTimedRuns = 20;  // solves timed per figure (the median reported)

// the CPU of a solve: its main controller's and its module controllers'
double Cpu(const Load& main, const std::vector<Load>& modules) {
  double c = main.cpu_seconds;
  for (const Load& l : modules) c += l.cpu_seconds;
  return c;
}

// the 50-curve figures, the paper curves' times and loads: HYPERFIT_WHOLEBODY_REPORT=1
TEST(WholeBody, Report) {
  if (!std::getenv("HYPERFIT_WHOLEBODY_REPORT")) GTEST_SKIP() << "set HYPERFIT_WHOLEBODY_REPORT=1";
  const int curves = std::atoi(std::getenv("HYPERFIT_WHOLEBODY_REPORT")) > 1 ? std::atoi(std::getenv("HYPERFIT_WHOLEBODY_REPORT")) : 50;
  for (const Start start : {Start::kModuleFits, Start::kSingleFit, Start::kBest}) {
    WholeBodyParams wp;
    wp.start = start;
    for (const double amp : {10.0, 25.0, 45.0}) {
      std::vector<double> def;
      const Figures f = RobotMade(curves, amp, wp, start == Start::kModuleFits ? &def : nullptr);
      std::printf("start %d amp %4.0f: median rms %.2e worst %.2e | time median %.2f ms | main %.1f%% | "
                  "largest/mean module %.2f",
                  static_cast<int>(start), amp, Median(f.rms), f.worst(), 1e3 * Median(f.seconds),
                  100 * Median(f.main_share), Median(f.imbalance));
      if (!def.empty()) std::printf(" | modular median %.3f | stalled %d", Median(def), f.stalled);
      std::printf("\n");
    }
  }
  for (const std::string name : {"paper_2d", "paper_3d"}) {
    const PaperCase p = Paper(name);
    {
      // the fixed-junction scheme on the same curve, in this process: the scenario's settings, 1 thread
      SchemeParams sp = LoadScenario(test::Source("scenarios/" + name + ".yaml")).scheme;
      sp.method = Method::kModular;
      sp.threads = 1;
      Scheme scheme(p.chain, sp);
      std::vector<double> t, cpu;
      SchemeResult d;
      for (int rep = 0; rep < kTimedRuns; ++rep) {
        d = scheme.Solve(p.curve, p.base);
        t.push_back(d.seconds);
        cpu.push_back(Cpu(d.load.main, d.load.modules));
      }
      std::printf("%s modular: rms %.4f | median %.2f ms wall, %.2f ms cpu\n", name.c_str(), d.shape.rms,
                  1e3 * Median(t), 1e3 * Median(cpu));
      // ... as a starting point (its own base: it may have rolled it)
      WholeBodySolver solver(p.chain, WholeBodyParams{});
      const WholeBodyResult r = solver.SolveFrom(p.curve, d.base, d.q);
      std::printf("%s from modular's answer: rms %.4f iterations %d, %.2f ms wall\n", name.c_str(),
                  Rms(p.chain, r, p.curve), r.iterations, 1e3 * r.seconds);
    }
    for (const Start start : {Start::kModuleFits, Start::kSingleFit, Start::kBest}) {
      WholeBodyParams wp;
      wp.start = start;
      WholeBodySolver solver(p.chain, wp);
      std::vector<double> t, cpu;
      WholeBodyResult r;
      for (int rep = 0; rep < kTimedRuns; ++rep) {
        r = solver.Solve(p.curve, p.base);
        t.push_back(r.seconds);
        cpu.push_back(Cpu(r.main, r.modules));
      }
      Figures f;
      AddLoad(r, &f);
      std::printf("%s start %d: rms %.4f (fits %.4f single %.4f) iterations %d tip %.1e gap %.1e | "
                  "median %.2f ms wall, %.2f ms cpu | main %.1f%% | largest/mean module %.2f\n",
                  name.c_str(), static_cast<int>(start), Rms(p.chain, r, p.curve),
                  r.cost_module_fits >= 0 ? std::sqrt(r.cost_module_fits / r.links) : -1.0,
                  r.cost_single_fit >= 0 ? std::sqrt(r.cost_single_fit / r.links) : -1.0, r.iterations,
                  r.tip_distance, r.node_gap, 1e3 * Median(t), 1e3 * Median(cpu), 100 * f.main_share[0],
                  f.imbalance[0]);
      if (start == Start::kModuleFits) ReportRoundCosts(p, r);
    }
  }
}

}  // namespace
}  // namespace hyperfit
