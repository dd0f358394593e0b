// Degenerate geometry: unreachable segments get a status and the best configuration inside
// the joint limits; singular Jacobians get a damped step; never a NaN.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "hyperfit/scheme/scheme.h"
#include "test_util.h"

namespace hyperfit {
namespace {

Chain ChainOf(const MjModelPtr& m) { return Chain::FromModel(m.get(), "test"); }

Pose TangentBase(const Backbone& b) {
  Pose X;
  X.p = b.point(0);
  X.R = MinimalRotation(Eigen::Vector3d::UnitX(), b.tangent(0));
  return X;
}

// a snake whose joints turn at most `range_deg` each
MjModelPtr StiffSnake(double range_deg) {
  SnakeSpec s;
  s.name = "stiff";
  s.range_deg = range_deg;
  return LoadModelFromString(SnakeXml(s));
}

// straight along +x for `straight`, a half circle of radius r, straight back for `back`
Backbone Hairpin(double straight, double r, double back, double spacing = 0.02) {
  std::vector<Eigen::Vector3d> pts;
  const int n_out = static_cast<int>(std::round(straight / spacing)), n_back = static_cast<int>(std::round(back / spacing));
  for (int i = 0; i < n_out; ++i) pts.emplace_back(i * spacing, 0, 0);
  const int arc = std::max(8, static_cast<int>(std::ceil(M_PI * r / spacing)));
  for (int i = 0; i < arc; ++i) {
    const double a = -M_PI / 2 + M_PI * i / arc;
    pts.emplace_back(straight + r * std::cos(a), r + r * std::sin(a), 0);
  }
  for (int i = 0; i <= n_back; ++i) pts.emplace_back(straight - i * spacing, 2 * r, 0);
  return Backbone::FromPoints(pts, M_PI / 2).Resampled(spacing);
}

void ExpectFiniteAndInLimits(const Chain& chain, const SchemeResult& r) {
  ASSERT_EQ(static_cast<int>(r.q.size()), chain.joints());
  for (int i = 0; i < chain.joints(); ++i) {
    EXPECT_TRUE(std::isfinite(r.q[i])) << "q[" << i << "]";
    EXPECT_GE(r.q[i], chain.lower(i) - 1e-12) << "q[" << i << "]";
    EXPECT_LE(r.q[i], chain.upper(i) + 1e-12) << "q[" << i << "]";
  }
  EXPECT_TRUE(std::isfinite(r.tip_error));
  EXPECT_TRUE(std::isfinite(r.tip_angle_error));
  EXPECT_TRUE(std::isfinite(r.shape.rms));
  EXPECT_TRUE(std::isfinite(r.shape.frechet));
  for (const ModuleReport& m : r.modules) {
    EXPECT_TRUE(std::isfinite(m.junction_pos_error));
    EXPECT_TRUE(std::isfinite(m.junction_rot_error));
    EXPECT_TRUE(std::isfinite(m.solution.pos_error));
    EXPECT_TRUE(std::isfinite(m.solution.rot_error));
  }
}

// The first segment turns by 180 degrees; eight joints of +-15 degrees turn the module's end
// by at most 120: its end frame is out of reach within the limits.
TEST(Degenerate, HairpinTighterThanTheLimitsGetsAStatusAndTheBestInLimitConfiguration) {
  const MjModelPtr model = StiffSnake(15);
  const Chain chain = ChainOf(model);
  const Backbone curve = Hairpin(8, 0.6, 40);
  for (Method method : {Method::kModular, Method::kPaper, Method::kWlnOnly}) {
    SCOPED_TRACE(ToString(method));
    SchemeParams p;
    p.method = method;
    p.threads = 1;
    Scheme scheme(chain, p);
    const SchemeResult r = scheme.Solve(curve, TangentBase(curve));
    ExpectFiniteAndInLimits(chain, r);
    EXPECT_FALSE(r.all_met);
    const ModuleSolution& m1 = r.modules[0].solution;
    EXPECT_TRUE(m1.status == SolveStatus::kUnreachable || m1.status == SolveStatus::kMaxIterations)
        << ToString(m1.status);
    // (the assembled junction error: in modular mode the module's own rot_error reads 0 when
    // its position-only pass stalls)
    EXPECT_GT(r.modules[0].junction_rot_error, 0.5) << "solution pos " << m1.pos_error << " rot " << m1.rot_error << " msg " << m1.message;  // >= 60 deg short
    // the reported error is the configuration's own: measured again here
    ChainData d(chain);
    ForwardKinematics(chain, r.base, r.q.data(), &d);
    EXPECT_NEAR((d.frames[8].p - r.junctions[1].frame.p).norm(), r.modules[0].junction_pos_error, 1e-9);
  }
  // the bounded solver's answer is no worse than where it started (the fit): "best"
  SchemeParams p = test::ModularParams();
  p.threads = 1;
  Scheme scheme(chain, p);
  const SchemeResult r = scheme.Solve(curve, TangentBase(curve));
  const ModuleTask& task = r.solve_tasks[0];
  const Pose target = task.starts[0].frame.Inverse() * task.ends[0].frame;
  const ModuleSolution& m1 = r.modules[0].solution;
  ChainData dm(task.chain);
  ForwardKinematics(task.chain, Pose(), m1.q_fit.data(), &dm);
  const double fit_pos = (dm.frames.back().p - target.p).norm();
  const double fit_rot = RotationAngle(dm.frames.back().R, target.R);
  EXPECT_LE(m1.pos_error + m1.rot_error, fit_pos + fit_rot + 1e-9);
}

// Straight pose, target exactly along the module's axis: the Jacobian has no row along x
// (every joint axis is normal to the chain), so the step must be damped.
TEST(Degenerate, SingularJacobianAtTheStraightPoseIsDampedNeverNaN) {
  const MjModelPtr model = LoadModel(test::Source("models/snake24.xml"));
  const Chain module = ChainOf(model).Sub(0, 8);
  const double reach = module.length();
  for (bool bounded : {true, false}) {
    for (double x : {0.9 * reach, 0.5 * reach, reach, 1.1 * reach}) {
      SCOPED_TRACE(std::string(bounded ? "bounded " : "literal ") + std::to_string(x));
      Pose target;
      target.p = Eigen::Vector3d(x, 0, 0);
      WlnParams wp;
      wp.bounded = bounded;
      std::vector<double> q(8, 0.0), q_fit(8, 0.0);
      WlnSolver s(module);
      const WlnResult r = s.Solve(module, target, wp, q_fit.data(), q.data());
      for (int i = 0; i < 8; ++i) {
        EXPECT_TRUE(std::isfinite(q[i]));
        EXPECT_GE(q[i], module.lower(i) - 1e-12);
        EXPECT_LE(q[i], module.upper(i) + 1e-12);
      }
      EXPECT_TRUE(std::isfinite(r.pos_error));
      EXPECT_TRUE(std::isfinite(r.rot_error));
      if (x == reach) {
        // already there
        EXPECT_EQ(r.status, SolveStatus::kConverged);
        EXPECT_LT(r.pos_error, 1e-9);
      } else if (x > reach) {
        EXPECT_NE(r.status, SolveStatus::kConverged);
        EXPECT_NEAR(r.pos_error, x - reach, 1e-6);  // straight is the best there is
      } else {
        // the straight start is singular: something other than a plain Gauss-Newton step
        EXPECT_TRUE(r.singular || r.status != SolveStatus::kConverged || r.iterations > 0) << ToString(r.status);
      }
      // position-only and approach tasks from the same singular start
      for (TaskMode mode : {TaskMode::kPosition, TaskMode::kPositionAxis}) {
        std::vector<double> q2(8, 0.0);
        const WlnResult r2 = s.Solve(module, target, wp, q_fit.data(), q2.data(), mode);
        for (double v : q2) EXPECT_TRUE(std::isfinite(v));
        EXPECT_TRUE(std::isfinite(r2.pos_error));
      }
    }
  }
}

// A straight curve along the base axis: every segment is straight, every start singular.
TEST(Degenerate, StraightCurveAlongTheAxisIsMetWithoutNaN) {
  const MjModelPtr model = LoadModel(test::Source("models/snake24.xml"));
  const Chain chain = ChainOf(model);
  const Backbone curve = BezierBackbone({{0, 0, 0}, {40, 0, 0}}, 0.02);
  for (Method method : {Method::kModular, Method::kPaper, Method::kWlnOnly, Method::kFitOnly}) {
    SCOPED_TRACE(ToString(method));
    SchemeParams p;
    p.method = method;
    p.threads = 1;
    const SchemeResult r = Scheme(chain, p).Solve(curve, TangentBase(curve));
    ExpectFiniteAndInLimits(chain, r);
    EXPECT_LT(r.shape.max, 1e-6);
  }
}

// Curves that are legal but awkward: a tight 3-D spiral, a cusp-like Bézier turn.
TEST(Degenerate, AwkwardCurvesNeverGiveNaN) {
  const MjModelPtr model = LoadModel(test::Source("models/snake24.xml"));
  const Chain chain = ChainOf(model);
  const std::vector<std::vector<Eigen::Vector3d>> curves = {
      {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0}, {0, 2, 0}, {8, 2, 0}, {8, 8, 5}},
      {{0, 0, 0}, {30, 0, 0}, {30, 0.5, 0}, {0, 0.5, 0}, {0, 1, 0}, {30, 1, 0}},
      {{0, 0, 0}, {5, 5, 5}, {-5, 5, -5}, {5, -5, 5}, {-5, -5, -5}, {20, 0, 0}, {40, 10, 0}},
  };
  for (size_t c = 0; c < curves.size(); ++c) {
    SCOPED_TRACE(c);
    const Backbone curve = BezierBackbone(curves[c], 0.02);
    if (curve.length() < 12) continue;
    SchemeParams p;
    p.threads = 1;
    const SchemeResult r = Scheme(chain, p).Solve(curve, TangentBase(curve));
    ExpectFiniteAndInLimits(chain, r);
    for (const ModuleReport& m : r.modules) EXPECT_NE(m.solution.status, SolveStatus::kFailed);
  }
}

}  // namespace
}  // namespace hyperfit
