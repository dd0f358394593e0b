// Robot-made curves: the generating configuration lies on its own curve.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "hyperfit/curve/robot_made.h"
#include "hyperfit/scheme/assemble.h"
#include "test_util.h"

namespace hyperfit {
namespace {

constexpr double kSpacing = 0.02;

RobotMadeCurve Made(const Chain& chain, double amplitude_deg, std::uint64_t seed, CatmullRom kind = CatmullRom::kUniform) {
  std::mt19937_64 rng(seed);
  const std::vector<double> q = RandomJoints(chain, amplitude_deg * kDeg, rng);
  return RobotMadeBackbone(chain, chain.model_base(), q, kSpacing, kind);
}

TEST(RobotMade, LinkEndsAreSamplesOfTheCurve) {
  const Chain chain = test::Snake24();
  for (CatmullRom kind : {CatmullRom::kUniform, CatmullRom::kCentripetal}) {
    const RobotMadeCurve r = Made(chain, 45, 3, kind);
    ASSERT_EQ(static_cast<int>(r.ends.size()), chain.joints() + 1);
    for (const Eigen::Vector3d& e : r.ends) EXPECT_LT(r.curve.Nearest(e).distance, 1e-9);
    // the project's own metric agrees: shape RMS 0 for the configuration that made the curve
    const ShapeMetrics m = MeasureShape(chain, r.base, r.q.data(), r.curve, r.curve.length(), chain.joints(), false);
    EXPECT_LT(m.max, 1e-9);
    EXPECT_GE(r.curve.length(), chain.length() - 1e-9);  // a spline through the link ends is no shorter
  }
}

TEST(RobotMade, StartsAtTheBaseAlongItsXAxis) {
  const Chain chain = test::Snake24();
  const RobotMadeCurve r = Made(chain, 25, 5);
  EXPECT_LT((r.curve.point(0) - chain.model_base().p).norm(), 1e-12);
  EXPECT_LT((r.curve.tangent(0) - chain.model_base().R.col(0)).norm(), 1e-12);
  EXPECT_LT((r.curve.point(r.curve.size() - 1) - r.ends.back()).norm(), 1e-12);
  EXPECT_LE(r.curve.max_spacing(), kSpacing * (1 + 1e-3));  // uniform in arc length to the dense estimate
}

TEST(RobotMade, JointsWithinTheAmplitudeAndTheSameDrawsScaled) {
  const Chain chain = test::Snake24();
  std::mt19937_64 a(11), b(11);
  const std::vector<double> q10 = RandomJoints(chain, 10 * kDeg, a), q40 = RandomJoints(chain, 40 * kDeg, b);
  for (int i = 0; i < chain.joints(); ++i) {
    EXPECT_LE(std::abs(q10[i]), 10 * kDeg);
    EXPECT_NEAR(q40[i], 4 * q10[i], 1e-12);  // the snake's limits (70 deg) do not cut 40 deg
  }
  // the limits cut an amplitude beyond them
  std::mt19937_64 c(11);
  for (double v : RandomJoints(chain, 89 * kDeg, c)) EXPECT_LE(std::abs(v), 70 * kDeg + 1e-12);
}

TEST(RobotMade, Deterministic) {
  const Chain chain = test::Snake24();
  const RobotMadeCurve a = Made(chain, 45, 9), b = Made(chain, 45, 9), c = Made(chain, 45, 10);
  EXPECT_EQ(a.q, b.q);
  EXPECT_TRUE(a.curve.points() == b.curve.points());
  EXPECT_TRUE(a.curve.tangents() == b.curve.tangents());
  EXPECT_NE(a.q, c.q);
}

TEST(RobotMade, StraightRobotMakesAStraightLine) {
  const Chain chain = test::Snake24();
  const RobotMadeCurve r = RobotMadeBackbone(chain, chain.model_base(), std::vector<double>(chain.joints(), 0.0), kSpacing);
  EXPECT_NEAR(r.curve.length(), chain.length(), 1e-9);
  for (int i = 0; i < r.curve.size(); ++i) EXPECT_LT(std::hypot(r.curve.point(i).y(), r.curve.point(i).z()), 1e-12);
}

TEST(RobotMade, RejectsBadKnots) {
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  EXPECT_THROW(CatmullRomBackbone({Eigen::Vector3d::Zero()}, x, kSpacing), std::invalid_argument);
  EXPECT_THROW(CatmullRomBackbone({Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}, x, kSpacing), std::invalid_argument);
  EXPECT_THROW(CatmullRomBackbone({Eigen::Vector3d::Zero(), x}, x, 0), std::invalid_argument);
  EXPECT_THROW(CatmullRomBackbone({Eigen::Vector3d::Zero(), x}, Eigen::Vector3d::Zero(), kSpacing), std::invalid_argument);
}

}  // namespace
}  // namespace hyperfit
