// The modular control scheme: fit recovery, constraint satisfaction, WLN, determinism.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>

#include "hyperfit/model/snake_generator.h"
#include "hyperfit/scheme/choose.h"
#include "hyperfit/scheme/scheme.h"
#include "test_util.h"

namespace hyperfit {
namespace {

using test::kPaper2d;
using test::kPaper3d;
using test::Snake24;
using test::TangentBase;
using test::BoltedParams;
using test::SwayingCurve;

// the robot's own link-end polyline at q, resampled
Backbone Traced(const Chain& c, const std::vector<double>& q, double spacing = 0.01) {
  ChainData d(c);
  ForwardKinematics(c, Pose(), q.data(), &d);
  std::vector<Eigen::Vector3d> pts;
  for (const Pose& f : d.frames) pts.push_back(f.p);
  return Backbone::FromPoints(pts, M_PI).Resampled(spacing);
}

TEST(Fit, RecoversACurveTracedAtGridAngles) {
  const Chain module = Snake24().Sub(0, 8);
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> step(-6, 6);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<double> q(8);
    for (double& v : q) v = 5 * kDeg * step(rng);
    const Backbone curve = Traced(module, q, 0.005);
    for (int k : {1, 2}) {
      FitParams fp;
      fp.k = k;
      GridFitter fitter;
      std::vector<double> qf(8);
      const FitStats s = fitter.Fit(module, curve, fp, qf.data());
      EXPECT_LT(s.cost, 1e-10) << "trial " << trial << " k " << k;
      for (int i = 0; i < 8; ++i) EXPECT_NEAR(qf[i], q[i], 1e-9) << "trial " << trial << " k " << k;
    }
  }
}

TEST(Fit, PruningKeepsTheArgmin) {
  // branch-and-bound from an incumbent (the cheaper of the previous same-axis joint's angle and
  // the joint-by-joint nearest pose) against the plain exhaustive search: the same angles and
  // cost, less work; both paper curves, from their starts and along their last (tightest)
  // stretches, overlapping windows too
  const Chain module = Snake24().Sub(0, 8);
  for (const auto* control : {&kPaper2d, &kPaper3d}) {
    const Backbone whole = BezierBackbone(*control, 0.02);
    for (const bool tail : {false, true}) {
      const Backbone curve = tail ? whole.Slice(whole.size() - 601, whole.size() - 1) : whole.Slice(0, 600);
      for (int k : {1, 2, 3}) {
        for (int commit : {0, 1}) {
          FitParams a, b;
          a.k = b.k = k;
          a.commit = b.commit = commit;
          b.prune = false;
          GridFitter fa, fb;
          std::vector<double> qa(8), qb(8);
          Pose base;  // on the curve's first point, along its tangent
          base.p = curve.point(0);
          base.R = MinimalRotation(Eigen::Vector3d::UnitX(), curve.tangent(0));
          const FitStats sa = fa.Fit(module, curve, 0, curve.size() - 1, base, a, qa.data());
          const FitStats sb = fb.Fit(module, curve, 0, curve.size() - 1, base, b, qb.data());
          EXPECT_EQ(qa, qb) << "k " << k << " commit " << commit;
          EXPECT_DOUBLE_EQ(sa.cost, sb.cost);
          if (k > 1) {
            EXPECT_LT(sa.evaluations, sb.evaluations);  // k = 1 has nothing to prune below
          }
          EXPECT_LT(sa.distance_tests, sb.distance_tests);  // ... but its distances stop early
        }
      }
    }
  }
}

TEST(Fit, AFitterReusedAcrossManyJointsFitsAsAFreshOne) {
  // the fitter keeps its grid tables between fits (at most 64, then it starts over): a fitter
  // that has filled its tables with 64 pitch-joint grids (one step each) must fit a yaw-pitch
  // module exactly as a fresh one does, across the start-over inside a window's set-up
  SnakeSpec planar_spec;
  planar_spec.pattern = "planar";
  planar_spec.name = "planar";
  const MjModelPtr m = LoadModelFromString(SnakeXml(planar_spec));
  const Chain planar = Chain::FromModel(m.get(), "planar").Sub(0, 8);  // pitch joints only
  const Chain snake = Snake24().Sub(1, 8);                             // pitch, yaw, pitch, ...
  const Backbone curve = BezierBackbone(kPaper2d, 0.02).Slice(0, 600);
  for (int k : {1, 2, 3}) {
    FitParams fp;
    fp.k = k;
    GridFitter fresh, used;
    std::vector<double> q_fresh(8), q_used(8), q(8);
    const double c_fresh = fresh.Fit(snake, curve, fp, q_fresh.data()).cost;
    for (int s = 0; s < 64; ++s) {
      FitParams f = fp;
      f.step = fp.step + s * 1e-7;
      used.Fit(planar, curve, f, q.data());
    }
    const double c_used = used.Fit(snake, curve, fp, q_used.data()).cost;
    EXPECT_EQ(q_used, q_fresh) << "k " << k;
    EXPECT_EQ(c_used, c_fresh) << "k " << k;
  }
}

TEST(Scheme, MeetsEveryJunctionOnReachableCurves) {
  const Chain chain = Snake24();
  std::mt19937 rng(21);
  SchemeParams p = test::ModularParams();
  p.threads = 2;
  Scheme scheme(chain, p);
  int met = 0;
  const int trials = 8;
  for (int trial = 0; trial < trials; ++trial) {
    const std::vector<double> q = test::RandomQ(chain, rng, 0.25);
    const Backbone curve = Traced(chain, q, 0.01);
    const SchemeResult r = scheme.Solve(curve, Pose());
    for (int i = 0; i < chain.joints(); ++i) {
      EXPECT_GE(r.q[i], chain.lower(i));
      EXPECT_LE(r.q[i], chain.upper(i));
    }
    if (!r.all_met) continue;
    ++met;
    ChainData d(chain);
    ForwardKinematics(chain, r.base, r.q.data(), &d);  // the base may have rolled
    for (int j = 0; j < 3; ++j) {
      const int e = r.junctions[j + 1].index;
      const Pose& E = d.frames[8 * (j + 1)];
      EXPECT_LT((E.p - curve.point(e)).norm(), 1e-6);
      EXPECT_LT(std::acos(std::min(1.0, E.R.col(0).dot(curve.tangent(e)))), 1e-6);
    }
  }
  EXPECT_GE(met, trials - 1) << "reachable curves whose junctions were not all met";
}

TEST(Scheme, NearlyStraightSegmentsGetRoomToBend) {
  // A gently bent curve (curvature below 0.05) whose Eq. 1 segments have chords of 11.996,
  // 11.93 and 12.000 for modules 12 long: stretched that far, a module cannot also turn its end
  // onto the tangent. Junction shifts of whole steps reach no path (a junction moved back a
  // step makes the next segment too long); half steps do.
  const std::vector<Eigen::Vector3d> control = {{0, 0, 0},
                                                {6.689859506331793, 0, 0},
                                                {15.134250152501055, 0.5569343880851817, -2.442392100373891},
                                                {22.369690346071838, 0.3303811015457953, -1.1048364825264096},
                                                {24.700373741597993, 0.050593954225600785, 2.877714443059656},
                                                {34.52413855156025, -1.3818506722755193, 5.948860165427308},
                                                {43.405863968669706, -1.039607140608481, 8.212156742495932}};
  const Backbone curve = BezierBackbone(control, 0.02);
  SchemeParams p = test::ModularParams();
  p.threads = 1;
  Scheme scheme(Snake24(), p);
  const SchemeResult r = scheme.Solve(curve, TangentBase(curve));
  EXPECT_TRUE(r.choice.escalated);
  EXPECT_TRUE(r.choice.complete);
  EXPECT_TRUE(r.all_met);
  for (const ModuleReport& m : r.modules) EXPECT_EQ(m.solution.status, SolveStatus::kConverged);
  EXPECT_LT(r.shape.rms, 0.1);
}

struct PaperCase {
  const std::vector<Eigen::Vector3d>* control;
  double rms_limit;
};

TEST(Scheme, PaperCurvesMeetTheAcceptanceFigures) {
  const Chain chain = Snake24();
  for (const PaperCase pc : {PaperCase{&kPaper2d, 0.35}, PaperCase{&kPaper3d, 0.65}}) {
    const Backbone curve = BezierBackbone(*pc.control, 0.02);
    Scheme scheme(chain, test::ModularParams());
    const SchemeResult r = scheme.Solve(curve, TangentBase(curve));
    EXPECT_LT(r.tip_error, 1e-6);
    EXPECT_LT(r.tip_angle_error, 1e-6);
    for (const ModuleReport& m : r.modules) {
      EXPECT_EQ(m.solution.status, SolveStatus::kConverged);
      EXPECT_LT(m.junction_pos_error, 1e-6);
      EXPECT_LT(m.junction_rot_error, 1e-6);
      EXPECT_LT(m.junction_curve_distance, 1e-6);
    }
    EXPECT_TRUE(r.all_met);
    EXPECT_TRUE(r.choice.surveyed);
    EXPECT_TRUE(r.choice.complete);
    EXPECT_LE(r.shape.rms, pc.rms_limit);
    // Eq. 1's own junctions: module 1's end frame is out of reach on both paper curves,
    // reported, not hidden
    SchemeParams paper_junctions = test::ModularParams();
    UseEquationOneJunctions(&paper_junctions);
    Scheme plain(chain, paper_junctions);
    const SchemeResult rp = plain.Solve(curve, TangentBase(curve));
    EXPECT_FALSE(rp.choice.complete);
    EXPECT_EQ(rp.modules[0].solution.status, SolveStatus::kUnreachable);
    EXPECT_FALSE(rp.all_met);
    EXPECT_GE(rp.repaired, 1);  // the modules after it, from the frame it reached
  }
}

TEST(Scheme, PaperMethodAsWrittenMissesTheTip) {
  const Chain chain = Snake24();
  const Backbone curve = BezierBackbone(kPaper2d, 0.02);
  SchemeParams p = test::ModularParams();
  p.method = Method::kPaper;
  const SchemeResult r = Scheme(chain, p).Solve(curve, TangentBase(curve));
  EXPECT_GT(r.tip_error, 1.0);
  EXPECT_NE(r.modules[0].solution.status, SolveStatus::kConverged);
}

TEST(Scheme, ParallelEqualsSerialBitForBit) {
  const Chain chain = Snake24();
  const Backbone curve = BezierBackbone(kPaper3d, 0.02);
  SchemeParams serial = test::ModularParams(), parallel = test::ModularParams();
  serial.threads = 1;
  parallel.threads = 3;
  Scheme s1(chain, serial), s3(chain, parallel);
  const SchemeResult a = s1.Solve(curve, TangentBase(curve));
  const SchemeResult b = s3.Solve(curve, TangentBase(curve));
  const SchemeResult c = s3.Solve(curve, TangentBase(curve));
  EXPECT_EQ(a.q, b.q);
  EXPECT_EQ(b.q, c.q);
}

TEST(Track, WarmTicksMeetEveryJunctionAndKeepTheChoice) {
  const Chain chain = Snake24();
  Scheme scheme(chain, BoltedParams(1));
  const Backbone c0 = SwayingCurve(0);
  const Pose base = TangentBase(c0);
  SchemeResult r = scheme.Solve(c0, base);
  ASSERT_TRUE(r.all_met);
  int warm = 0;
  for (int tick = 1; tick <= 40; ++tick) {
    const Backbone c = SwayingCurve(tick);
    SchemeResult next = scheme.Track(c, base, r);
    ASSERT_TRUE(next.all_met) << "tick " << tick;
    EXPECT_EQ(next.load.main.evaluations, 0);
    warm += next.warm;
    if (next.warm) {
      // the junctions keep their shifts from Eq. 1's points and their rolls move little
      for (size_t j = 1; j < next.junctions.size(); ++j) {
        EXPECT_LT((next.junctions[j].frame.p - r.junctions[j].frame.p).norm(), 0.2) << "tick " << tick;
        EXPECT_LT(RotationAngle(next.junctions[j].frame.R, r.junctions[j].frame.R), 0.2) << "tick " << tick;
      }
      // a tick moves every joint a little: the previous answer seeds it
      double dq = 0;
      for (size_t i = 0; i < r.q.size(); ++i) dq = std::max(dq, std::abs(next.q[i] - r.q[i]));
      EXPECT_LT(dq, 0.2) << "tick " << tick;
      EXPECT_EQ(next.shape.points, 0) << "a tick measures no curve metrics";
      scheme.Measure(c, &next, false);
      EXPECT_LT(next.shape.rms, 0.6) << "tick " << tick;
      EXPECT_LT(ModuleShapeRms(next), 0.6) << "tick " << tick;
    }
    r = next;
  }
  EXPECT_GE(warm, 30);  // a swaying curve mostly keeps its junctions
}

TEST(Track, ParallelTicksEqualSerialOnesBitForBit) {
  const Chain chain = Snake24();
  Scheme s1(chain, BoltedParams(1)), s3(chain, BoltedParams(3));
  const Backbone c0 = SwayingCurve(0);
  const Pose base = TangentBase(c0);
  SchemeResult a = s1.Solve(c0, base), b = s3.Solve(c0, base);
  for (int tick = 1; tick <= 10; ++tick) {
    a = s1.Track(SwayingCurve(tick), base, a);
    b = s3.Track(SwayingCurve(tick), base, b);
    ASSERT_EQ(a.q, b.q) << "tick " << tick;
  }
}

TEST(Track, RunsOfALongRobotJoinOnWholeFrames) {
  const Chain chain = test::Snake96();
  Scheme s1(chain, BoltedParams(1)), s2(chain, BoltedParams(2));
  const Backbone c0 = test::BreathingHelix(0);
  const Pose base = TangentBase(c0);
  SchemeResult a = s1.Solve(c0, base), b = s2.Solve(c0, base);
  ASSERT_TRUE(a.all_met);
  const double cold_rms = ModuleShapeRms(a);
  ChainData data(chain);
  for (int tick = 1; tick <= 8; ++tick) {
    a = s1.Track(test::BreathingHelix(tick), base, a);
    b = s2.Track(test::BreathingHelix(tick), base, b);
    ASSERT_EQ(a.q, b.q) << "tick " << tick << ": the runs' answers depend on the thread count";
    ASSERT_TRUE(a.warm && a.all_met) << "tick " << tick;
    EXPECT_EQ(a.tick, tick);
    EXPECT_LT(ModuleShapeRms(a), 1.2 * cold_rms) << "tick " << tick;
    // every module starts on its junction's whole frame, the runs' first ones included: the
    // robot is one chain, not runs that meet in position and tangent only
    ForwardKinematics(chain, a.base, a.q.data(), &data);
    for (size_t j = 1; j < a.junctions.size(); ++j) {
      EXPECT_LT((data.frames[j * 8].p - a.junctions[j].frame.p).norm(), 1e-6) << "tick " << tick << " junction " << j;
      EXPECT_LT(RotationAngle(data.frames[j * 8].R, a.junctions[j].frame.R), 1e-6) << "tick " << tick << " junction " << j;
    }
  }
}

TEST(Track, ChoosesAgainWhenThePreviousAnswerDoesNotFit) {
  // a previous result for another robot length (no modules) cannot seed a tick: Solve runs
  const Chain chain = Snake24();
  Scheme scheme(chain, BoltedParams(1));
  const Backbone c = SwayingCurve(0);
  const SchemeResult r = scheme.Track(c, TangentBase(c), SchemeResult());
  EXPECT_TRUE(r.rechosen);
  EXPECT_FALSE(r.warm);
  EXPECT_TRUE(r.all_met);
  EXPECT_EQ(r.q, scheme.Solve(c, TangentBase(c)).q);
}

TEST(Wln, GivesUpOnlyAtItsIterationAndOnlyAboveItsError) {
  // a survey's tests give up early: a solve whose error at the give-up iteration is below the
  // threshold runs exactly as without it; one above it stops there
  const Chain module = Snake24().Sub(0, 8);
  WlnParams plain, early, probe;
  plain.bounded = early.bounded = probe.bounded = true;
  // (a give-up iteration past the budget: never given up, and no position-first pass, as a test)
  plain.give_up_iteration = probe.give_up_iteration = 1000;
  plain.max_iterations = early.max_iterations = 12;
  early.give_up_iteration = probe.max_iterations = 3;
  early.give_up_error = 0.003;
  std::mt19937 rng(11);
  int kept = 0, gave_up = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const std::vector<double> q_true = test::RandomQ(module, rng, 1.0);
    ChainData d(module);
    ForwardKinematics(module, Pose(), q_true.data(), &d);
    Pose target = d.frames[8];
    if (trial % 2) target.p *= 1.15;  // some out of reach
    // (reachable targets from near their configuration: most solve within the give-up)
    std::vector<double> q0 = test::RandomQ(module, rng, 0.3);
    if (trial % 2 == 0)
      for (int i = 0; i < 8; ++i) q0[i] = std::clamp(q_true[i] + 0.1 * q0[i], module.lower(i), module.upper(i));
    std::vector<double> qa = q0, qb = q0, qp = q0;
    WlnSolver s(module);
    const WlnResult a = s.Solve(module, target, plain, q0.data(), qa.data());
    const WlnResult b = s.Solve(module, target, early, q0.data(), qb.data());
    const WlnResult p = s.Solve(module, target, probe, q0.data(), qp.data());
    const bool above = std::max(p.pos_error, p.rot_error) > early.give_up_error;
    if (above && p.status != SolveStatus::kConverged) {
      ++gave_up;
      EXPECT_EQ(b.status, SolveStatus::kUnreachable);
      EXPECT_EQ(b.iterations, 3);
      EXPECT_EQ(qb, qp);
    } else {
      ++kept;
      EXPECT_EQ(qb, qa);
      EXPECT_EQ(b.status, a.status);
      EXPECT_EQ(b.iterations, a.iterations);
    }
  }
  EXPECT_GT(kept, 0);
  EXPECT_GT(gave_up, 0);
}

TEST(Wln, ConvergesToTightToleranceAndNeverReturnsNaN) {
  const Chain module = Snake24().Sub(0, 8);
  std::mt19937 rng(4);
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<double> q_true = test::RandomQ(module, rng, 0.5);
    ChainData d(module);
    ForwardKinematics(module, Pose(), q_true.data(), &d);
    std::vector<double> q(8, 0.0), q_fit(8, 0.0);
    WlnSolver s(module);
    const WlnResult r = s.Solve(module, d.frames[8], WlnParams(), q_fit.data(), q.data());
    for (double v : q) EXPECT_TRUE(std::isfinite(v));
    if (r.status == SolveStatus::kConverged) {
      EXPECT_LE(r.pos_error, 1e-9);
      EXPECT_LE(r.rot_error, 1e-9);
    }
  }
  // an unreachable target: a status, the best configuration within the limits, no NaN
  Pose far;
  far.p = {100, 0, 0};
  std::vector<double> q(8, 0.0), q_fit(8, 0.0);
  WlnSolver s(module);
  const WlnResult r = s.Solve(module, far, WlnParams(), q_fit.data(), q.data());
  EXPECT_EQ(r.status, SolveStatus::kUnreachable);
  EXPECT_NEAR(r.pos_error, 88, 1e-6);
  for (double v : q) EXPECT_TRUE(std::isfinite(v));
}

TEST(Scheme, ShortAndLongCurves) {
  const Chain chain = Snake24();
  // shorter than the robot: module 3 is beyond the curve and held straight
  const Backbone shortc = BezierBackbone({{0, 0, 0}, {10, 4, 0}, {20, 0, 0}}, 0.02);
  ASSERT_LT(shortc.length(), 24.5);
  const SchemeResult s = Scheme(chain, test::ModularParams()).Solve(shortc, TangentBase(shortc));
  EXPECT_EQ(s.modules[0].kind, ModuleKind::kFull);
  EXPECT_EQ(s.modules[2].kind, ModuleKind::kUncontrolled);
  for (int i = 16; i < 24; ++i) EXPECT_EQ(s.q[i], 0.0);
  EXPECT_NEAR(s.segmentation.ignored_length, 0, 1e-12);
  // longer: the rest is ignored and reported
  const Backbone longc = BezierBackbone({{0, 0, 0}, {20, 10, 0}, {40, -10, 0}, {60, 0, 0}}, 0.02);
  const SchemeResult l = Scheme(chain, test::ModularParams()).Solve(longc, TangentBase(longc));
  EXPECT_EQ(l.segmentation.controlled_modules, 3);
  EXPECT_GT(l.segmentation.ignored_length, longc.length() - 36 - 1e-9);
  for (double len : l.segmentation.segment_length) {
    EXPECT_LE(len, 12 + 1e-12);
    EXPECT_GE(len, 12 - 0.05);
  }
}

TEST(Scheme, AFailedModuleKeepsItsPreviousTarget) {
  const Chain chain = Snake24();
  const Backbone curve = BezierBackbone(kPaper2d, 0.02);
  Scheme scheme(chain, test::ModularParams());
  const std::vector<double> previous(24, 0.1);
  const SchemeResult r = scheme.Solve(curve, TangentBase(curve), &previous, 1);
  EXPECT_EQ(r.modules[1].solution.status, SolveStatus::kFailed);
  EXPECT_NE(r.modules[1].solution.message.find("injected"), std::string::npos);
  for (int i = 8; i < 16; ++i) EXPECT_EQ(r.q[i], 0.1);
}

TEST(Scheme, MoveTipChangesOnlyTheLastModule) {
  const Chain chain = Snake24();
  const Backbone curve = BezierBackbone(kPaper2d, 0.02);
  Scheme scheme(chain, test::ModularParams());
  const SchemeResult r = scheme.Solve(curve, TangentBase(curve));
  const Pose base = r.base;
  const Eigen::Vector3d goal = curve.point(curve.size() - 1) + Eigen::Vector3d(-1, 0.5, 0.5);
  const TipMoveResult t = scheme.MoveTip(r.q, base, goal);
  EXPECT_EQ(t.wln.status, SolveStatus::kConverged);
  EXPECT_LT(t.tip_error, 1e-8);
  for (int i = 0; i < 16; ++i) EXPECT_EQ(t.q[i], r.q[i]);
  EXPECT_EQ(t.max_body_motion, 0.0);
  EXPECT_GT(t.config_change, 0.0);
}

TEST(Shape, FrechetOfIdenticalPolylinesIsZero) {
  const std::vector<Eigen::Vector3d> a = {{0, 0, 0}, {1, 0, 0}, {2, 1, 0}};
  EXPECT_DOUBLE_EQ(DiscreteFrechet(a, a), 0.0);
  const std::vector<Eigen::Vector3d> b = {{0, 1, 0}, {1, 1, 0}, {2, 2, 0}};
  EXPECT_DOUBLE_EQ(DiscreteFrechet(a, b), 1.0);
}

}  // namespace
}  // namespace hyperfit

namespace hyperfit {
namespace {

TEST(ThreadPool, EveryBatchRunsEachIndexExactlyOnce) {
  // batches back to back (a late worker must never run an index of another batch), of 1 to
  // more than one packed batch (65535) jobs, on more threads than cores, spinning or blocking
  for (const int spin_us : {0, 100}) {
    for (const int threads : {2, 3, 5}) {
      ThreadPool pool(threads, std::chrono::microseconds(spin_us));
      for (const int count : {1, 2, 3, 7, 64, 1000, 70000}) {
        for (int rep = 0; rep < (count > 1000 ? 2 : 200); ++rep) {
          std::vector<std::atomic<int>> hits(count);
          std::atomic<int> bad_worker{0};
          pool.Run(count, [&](int worker, int i) {
            if (worker < 0 || worker >= threads) ++bad_worker;
            hits[i].fetch_add(1 + rep % 3, std::memory_order_relaxed);
          });
          int wrong = 0;
          for (int i = 0; i < count; ++i) wrong += hits[i].load() != 1 + rep % 3;
          ASSERT_EQ(wrong, 0) << count << " jobs, " << threads << " threads, spin " << spin_us;
          ASSERT_EQ(bad_worker.load(), 0);
        }
      }
    }
  }
}

TEST(ThreadPool, AThrowingJobLetsTheOthersRunAndIsRethrown) {
  // on workers and inline (one thread, or one job): every other job still runs, and Run throws
  // the job's exception after the batch, never from a worker (which would end the process)
  for (const int threads : {1, 2, 3}) {
    ThreadPool pool(threads);
    for (const int count : {1, 2, 50}) {
      std::vector<std::atomic<int>> hits(count);
      EXPECT_THROW(pool.Run(count,
                            [&](int, int i) {
                              hits[i].fetch_add(1);
                              if (i == count / 2) throw std::runtime_error("job " + std::to_string(i));
                            }),
                   std::runtime_error)
          << count << " jobs, " << threads << " threads";
      for (int i = 0; i < count; ++i) EXPECT_EQ(hits[i].load(), 1) << "job " << i << " of " << count;
      pool.Run(count, [&](int, int i) { hits[i].fetch_add(1); });  // the pool still works
      for (int i = 0; i < count; ++i) EXPECT_EQ(hits[i].load(), 2) << "job " << i << " of " << count;
    }
  }
}

}  // namespace
}  // namespace hyperfit

namespace hyperfit {
namespace {

TEST(ModuleController, WristTestPassesEveryReachedFrameAndRejectsAWristOutOfReach) {
  // necessary only: every frame a module actually reaches, with any roll, passes; a frame whose
  // position is within the module's length but whose axis points back at the base fails
  for (const std::string pattern : {"yaw-pitch", "pitch-yaw", "universal", "yaw-pitch-roll"}) {
    MjModelPtr model = test::Snake(pattern);
    const Chain robot = Chain::FromModel(model.get(), pattern);
    for (const Chain& chain : {robot.Sub(0, 8), robot.Sub(8, 8)}) {
      std::mt19937 rng(7);
      ChainData data(chain);
      for (int k = 0; k < 2000; ++k) {
        const std::vector<double> q = test::RandomQ(chain, rng, k % 2 ? 1.0 : 0.2);
        ForwardKinematics(chain, Pose(), q.data(), &data);
        Pose target = data.frames[chain.joints()];
        target.R = target.R * AxisRotation(Eigen::Vector3d::UnitX(), 0.37 * k);  // any roll
        ASSERT_TRUE(WristWithinReach(chain, target)) << pattern << " sample " << k;
      }
      ForwardKinematics(chain, Pose(), std::vector<double>(chain.joints(), 0.0).data(), &data);
      Pose back = data.frames[chain.joints()];  // straight: the end at the module's length
      back.p = chain.root_offset().p + 0.97 * (back.p - chain.root_offset().p);
      back.R = back.R * AxisRotation(Eigen::Vector3d::UnitZ(), M_PI);  // x axis back to the base
      EXPECT_LT((back.p - chain.root_offset().p).norm(), chain.length()) << pattern;
      EXPECT_FALSE(WristWithinReach(chain, back)) << pattern;
    }
  }
}

}  // namespace
}  // namespace hyperfit
