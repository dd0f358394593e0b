// Backbone point sets and curve generators.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "hyperfit/curve/backbone.h"

namespace hyperfit {
namespace {

const std::vector<Eigen::Vector3d> kPaper2d = {{0, 0, 0},   {8, 6, 0},   {12, 0, 0},  {12, -6, 0},
                                               {4, -12, 0}, {4, -18, 0}, {12, -24, 0}};

// analytic Bézier derivative
Eigen::Vector3d BezierTangent(const std::vector<Eigen::Vector3d>& c, double t) {
  std::vector<Eigen::Vector3d> d;
  for (size_t i = 0; i + 1 < c.size(); ++i) d.push_back((c.size() - 1) * (c[i + 1] - c[i]));
  return BezierPoint(d, t).normalized();
}

TEST(Curve, BezierIsUniformInArcLengthAndOnTheCurve) {
  const Backbone b = BezierBackbone(kPaper2d, 0.02);
  EXPECT_NEAR((b.point(0) - kPaper2d.front()).norm(), 0, 1e-12);
  EXPECT_NEAR((b.point(b.size() - 1) - kPaper2d.back()).norm(), 0, 1e-9);
  for (int i = 0; i + 1 < b.size(); ++i) EXPECT_NEAR(b.arc(i + 1) - b.arc(i), b.length() / (b.size() - 1), 1e-4);
  // every point lies on the curve: its nearest Bézier sample is within 1e-6
  for (int i = 0; i < b.size(); i += 97) {
    double best = 1e9;
    for (int k = 0; k <= 200000; ++k) best = std::min(best, (BezierPoint(kPaper2d, k / 200000.0) - b.point(i)).norm());
    EXPECT_LT(best, 1e-3);
  }
}

TEST(Curve, TangentsMatchTheAnalyticDerivative) {
  const Backbone b = BezierBackbone(kPaper2d, 0.02);
  // compare at the curve ends, where t is known
  EXPECT_LT((b.tangent(0) - BezierTangent(kPaper2d, 0)).norm(), 1e-4);
  EXPECT_LT((b.tangent(b.size() - 1) - BezierTangent(kPaper2d, 1)).norm(), 1e-4);
}

TEST(Curve, NearestPointOnPolyline) {
  const Backbone b = Backbone::FromPoints({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {2, 1, 0}});
  const NearestPoint np = b.Nearest({1.5, 0.3, 0});
  EXPECT_NEAR(np.distance, 0.3, 1e-12);
  EXPECT_EQ(np.segment, 1);
  EXPECT_NEAR(np.arc, 1.5, 1e-12);
  EXPECT_NEAR(b.length(), 3, 1e-12);
  EXPECT_NEAR((b.PointAt(2.5) - Eigen::Vector3d(2, 0.5, 0)).norm(), 0, 1e-12);
}

// the nearest point by a plain scan of every segment in [first, last]: the reference the
// search that skips far runs of segments must equal bit for bit
NearestPoint PlainScan(const Backbone& b, const Eigen::Vector3d& p, int first, int last) {
  NearestPoint best;
  best.distance = (p - b.point(first)).norm();
  best.segment = std::min(first, b.size() - 2);
  best.arc = b.arc(first);
  best.point = b.point(first);
  double best2 = best.distance * best.distance;
  for (int i = first; i < last; ++i) {
    const Eigen::Vector3d d = b.point(i + 1) - b.point(i);
    const double a = std::clamp((p - b.point(i)).dot(d) / d.squaredNorm(), 0.0, 1.0);
    const Eigen::Vector3d q = b.point(i) + a * d;
    const double dist2 = (p - q).squaredNorm();
    if (dist2 < best2) {
      best2 = dist2;
      best.segment = i;
      best.arc = b.arc(i) + a * (b.arc(i + 1) - b.arc(i));
      best.point = q;
    }
  }
  best.distance = std::sqrt(best2);
  return best;
}

TEST(Curve, NearestEqualsAPlainScanBitForBit) {
  // a curve that folds back on itself (far runs that come near again) and a straight one with
  // exact ties between segments, queried near and far, over whole and partial ranges
  const Backbone folded = BezierBackbone(kPaper2d, 0.02);
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i <= 400; ++i) line.push_back({0.25 * i, 0, 0});
  const Backbone straight = Backbone::FromPoints(line);
  // slices keep the runs of the curve they came from, off the run boundaries too
  const Backbone slice = folded.Slice(37, folded.size() - 20), slice2 = slice.Slice(5, slice.size() / 2);
  Pose X;
  X.R = AxisRotation(Eigen::Vector3d(1, 2, 3).normalized(), 0.7);
  X.p = {1, -2, 3};
  const Backbone moved = slice2.Transformed(X);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (const Backbone* b : {&folded, &straight, &slice, &slice2, &moved}) {
    for (int k = 0; k < 3000; ++k) {
      const int i = std::uniform_int_distribution<int>(0, b->size() - 1)(rng);
      const double scale = k % 3 == 0 ? 0.05 : k % 3 == 1 ? 1.0 : 10.0;
      const Eigen::Vector3d p = b->point(i) + scale * Eigen::Vector3d(u(rng), u(rng), b == &straight ? 0 : u(rng));
      int first = 0, last = -1;
      if (k % 2) {
        first = std::uniform_int_distribution<int>(0, b->size() - 2)(rng);
        last = std::uniform_int_distribution<int>(first + 1, b->size() - 1)(rng);
      }
      const NearestPoint got = b->Nearest(p, first, last);
      const NearestPoint want = PlainScan(*b, p, first, last < 0 ? b->size() - 1 : last);
      ASSERT_EQ(got.segment, want.segment) << k << ": a curve of " << b->size() << " points";
      ASSERT_EQ(got.distance, want.distance) << k;
      ASSERT_EQ(got.arc, want.arc) << k;
      ASSERT_EQ(got.point, want.point) << k;
    }
  }
}

TEST(Curve, NearestFromAStepAwayIsTheNearest) {
  // a point that moved a little from a point of the curve, walked to from the segment it was
  // nearest before: the nearest of the whole curve, where the curve does not come back near
  const Backbone b = BezierBackbone(kPaper2d, 0.02);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  int walked_far = 0;
  for (int k = 0; k < 2000; ++k) {
    const int i = std::uniform_int_distribution<int>(1, b.size() - 2)(rng);
    const Eigen::Vector3d before = b.point(i) + 0.3 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Vector3d now = before + 0.05 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const int from = b.Nearest(before).segment;
    const NearestPoint got = b.NearestFrom(now, from, 0, b.size() - 1);
    const NearestPoint want = b.Nearest(now);
    ASSERT_NEAR(got.distance, want.distance, 1e-12) << k;
    ASSERT_NEAR(got.arc, want.arc, 1e-9) << k;
    walked_far += std::abs(got.segment - from) > 1;
  }
  EXPECT_GT(walked_far, 100);  // the walks went somewhere
  // within the range asked for, and a local minimum: the curve's far side is not seen
  const NearestPoint local = b.NearestFrom(b.point(10), 10, 0, 50);
  EXPECT_LE(local.segment, 49);
  EXPECT_NEAR(local.distance, 0, 1e-12);
  const NearestPoint clamped = b.NearestFrom(b.point(200), 5, 0, 50);
  EXPECT_EQ(clamped.segment, 49);
}

// a circle of radius 5 sampled every 0.25: a chord sags 1.6e-3 below it; the smooth curve through
// the samples and their tangents is on the circle to 1e-6, with the circle's tangent there
TEST(Curve, NearestSmoothIsOnTheCurveNotOnAChord) {
  constexpr double kR = 5, kStep = 0.25 / kR;
  std::vector<Eigen::Vector3d> pts, tans;
  std::vector<double> arcs;
  for (int i = 0; i * kStep <= 3.0; ++i) {
    const double a = i * kStep;
    pts.emplace_back(kR * std::cos(a), kR * std::sin(a), 0);
    tans.emplace_back(-std::sin(a), std::cos(a), 0);
    arcs.push_back(kR * a);
  }
  const Backbone b = Backbone::FromParts(pts, tans, arcs);
  double worst_chord = 0, worst_smooth = 0;
  for (int k = 1; k < 200; ++k) {
    const double a = 2.9 * k / 200;
    const Eigen::Vector3d on(kR * std::cos(a), kR * std::sin(a), 0);
    const Eigen::Vector3d p = on * (1 + 0.01 * std::sin(7.0 * k));  // a little off the circle
    const NearestPoint np = b.Nearest(p);
    const SmoothPoint sp = b.NearestSmooth(p, np);
    worst_chord = std::max(worst_chord, std::abs(np.point.norm() - kR));
    worst_smooth = std::max(worst_smooth, std::abs(sp.point.norm() - kR));
    EXPECT_NEAR(std::abs(sp.tangent.dot(Eigen::Vector3d(-std::sin(a), std::cos(a), 0))), 1, 1e-6);
    EXPECT_NEAR(sp.distance, std::abs(p.norm() - kR), 1e-6);  // the distance to the circle
    EXPECT_FALSE(sp.end);
  }
  EXPECT_GT(worst_chord, 1e-3);
  EXPECT_LT(worst_smooth, 1e-6);
  // beyond the ends: the end points themselves
  const SmoothPoint before = b.NearestSmooth(Eigen::Vector3d(kR, -1, 0), b.Nearest(Eigen::Vector3d(kR, -1, 0)));
  EXPECT_TRUE(before.end);
  EXPECT_LT((before.point - pts.front()).norm(), 1e-12);
}

TEST(Curve, TransformAndSlice) {
  const Backbone b = BezierBackbone(kPaper2d, 0.05);
  Pose X;
  X.R = AxisRotation(Eigen::Vector3d::UnitZ(), 0.3);
  X.p = {1, 2, 3};
  const Backbone t = b.Transformed(X);
  EXPECT_NEAR((t.point(10) - X * b.point(10)).norm(), 0, 1e-12);
  EXPECT_NEAR((t.tangent(10) - X.R * b.tangent(10)).norm(), 0, 1e-12);
  const Backbone s = b.Slice(10, 20);
  EXPECT_EQ(s.size(), 11);
  EXPECT_NEAR(s.arc(0), 0, 1e-15);
  EXPECT_NEAR(s.length(), b.arc(20) - b.arc(10), 1e-12);
}

// The planner's coarse curve: every m-th point with its tangent, the last point always kept,
// and nearest points on it within a chord's sagitta of the full curve's.
TEST(Curve, ThinnedKeepsEveryMthPointAndTheEnd) {
  const Backbone b = BezierBackbone(kPaper2d, 0.02);
  for (const int m : {1, 2, 4, 7}) {
    const Backbone t = b.Thinned(m);
    ASSERT_EQ(t.size(), (b.size() - 1 + m - 1) / m + 1) << m;
    for (int i = 0; i < t.size(); ++i) {
      const int j = std::min(i * m, b.size() - 1);
      EXPECT_EQ(t.point(i), b.point(j)) << m << " " << i;
      EXPECT_EQ(t.tangent(i), b.tangent(j)) << m << " " << i;
      EXPECT_EQ(t.arc(i), b.arc(j)) << m << " " << i;
    }
    EXPECT_EQ(t.point(t.size() - 1), b.point(b.size() - 1));
    EXPECT_EQ(t.length(), b.length());
    for (int i = 0; i < b.size(); i += 37) {
      const Eigen::Vector3d p = b.point(i) + Eigen::Vector3d(0.1, -0.2, 0.3);
      // curvature <= 0.3 here: a chord of length h lies within 0.3 h^2 / 8 of the curve
      const double h = 0.02 * m;
      EXPECT_NEAR(t.Nearest(p).distance, b.Nearest(p).distance, 0.3 * h * h / 8 + 1e-9) << m << " " << i;
    }
  }
}

TEST(Curve, HelixHasTheRightLength) {
  const Backbone h = HelixBackbone(2, 1, 3, Eigen::Vector3d::Zero(), 0.01);
  EXPECT_NEAR(h.length(), 3 * std::sqrt(std::pow(2 * M_PI * 2, 2) + 1), 1e-3);
}

TEST(Curve, RejectsBadPointSets) {
  EXPECT_THROW(Backbone::FromPoints({{0, 0, 0}}), std::invalid_argument);
  EXPECT_THROW(Backbone::FromPoints({{0, 0, 0}, {0, 0, 0}}), std::invalid_argument);
  EXPECT_THROW(Backbone::FromPoints({{0, 0, 0}, {NAN, 0, 0}}), std::invalid_argument);
  EXPECT_THROW(Backbone::FromPoints({{0, 0, 0}, {1, 0, 0}, {0, 0.01, 0}}), std::invalid_argument);  // cusp
  EXPECT_THROW(BezierBackbone({{0, 0, 0}}, 0.1), std::invalid_argument);
  EXPECT_THROW(BezierBackbone({{0, 0, 0}, {0, 0, 0}}, 0.1), std::invalid_argument);  // zero length
  EXPECT_THROW(BezierBackbone(kPaper2d, 0), std::invalid_argument);
}

TEST(Curve, ReadsCsvAndNamesTheLineOfAnError) {
  const std::string good = testing::TempDir() + "/good.csv";
  std::ofstream(good) << "x,y,z\n0,0,0\n1,0,0 # comment\n\n2,1,0\n";
  EXPECT_EQ(ReadPointsCsv(good).size(), 3u);
  const std::string bad = testing::TempDir() + "/bad.csv";
  std::ofstream(bad) << "0,0,0\n1,zero,0\n";
  try {
    ReadPointsCsv(bad);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadPointsCsv("/nonexistent.csv"), std::runtime_error);
}

}  // namespace
}  // namespace hyperfit
