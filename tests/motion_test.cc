// Time-varying desired backbones (curve/motion.h) and their scenario keys (curve.motion, control).
#include <time.h>

#include <cmath>
#include <fstream>
#include <iostream>

#include <gtest/gtest.h>

#include "hyperfit/curve/motion.h"
#include "hyperfit/io/scenario.h"
#include "hyperfit/scheme/params.h"
#include "test_util.h"

namespace hyperfit {
namespace {

using V3 = Eigen::Vector3d;

constexpr double kRobot = 36;  // the 24-joint snake: 24 links of 1.5

// the 3-D path of the follow_the_leader example: yaw and pitch bends, curvature at most 0.08
const std::vector<V3> kPath = {{0, 0, 0}, {10, 0, 0}, {16, 4, 1}, {20, 10, 4}, {25, 15, 7}, {32, 15, 9}};

// BuildBase's pose for a curve with base {align: tangent, roll_deg: 0}
Pose TangentBase(const Backbone& c) {
  Pose X;
  X.p = c.point(0);
  X.R = MinimalRotation(V3::UnitX(), c.tangent(0));
  return X;
}

// the rules of Backbone::FromPoints hold for the curve's points
void ExpectValid(const Backbone& c) {
  EXPECT_NO_THROW(Backbone::FromPoints(std::vector<V3>(c.points()))) << c.size() << " points";
  for (int i = 0; i < c.size(); ++i) ASSERT_NEAR(c.tangent(i).norm(), 1, 1e-12);
}

MotionSpec FollowSpec(double speed = 1.5, double travel = 12) {
  MotionSpec m;
  m.type = "follow_the_leader";
  m.speed = speed;
  m.travel = travel;
  m.spacing = 0.02;
  return m;
}

TEST(Motion, StaticScenarioGivesItsCurveAndBase) {
  const Backbone c = BezierBackbone(kPath, 0.02);
  const Pose base = TangentBase(c);
  const Motion m(MotionSpec{}, c, base, kRobot);
  EXPECT_FALSE(m.moving());
  EXPECT_EQ(m.duration(), 0);
  const Motion::Sample s = m.At(3);
  EXPECT_EQ(s.curve.points(), c.points());
  EXPECT_EQ(s.base.p, base.p);
  EXPECT_FALSE(s.has_tip);
}

TEST(Motion, FollowTheLeaderSlidesTheBaseAlongItsXAxisOnAFixedPath) {
  const Backbone c = BezierBackbone(kPath, 0.02);
  const Pose scenario_base = TangentBase(c);
  const MotionSpec spec = FollowSpec();
  const Motion m(spec, c, scenario_base, kRobot);
  ASSERT_TRUE(m.moving());
  EXPECT_DOUBLE_EQ(m.duration(), 12 / 1.5);
  const V3 x = scenario_base.R.col(0);
  const Motion::Sample s0 = m.At(0);
  // at insertion 0 the base is BuildBase's pose for the lead-in (align: tangent)
  {
    Scenario sc;
    const Backbone lead = Backbone::FromPoints({c.point(0) - 12 * x, c.point(0)});
    const Pose want = BuildBase(sc, lead, Pose{});
    EXPECT_LT((s0.base.p - want.p).norm(), 1e-12);
    EXPECT_LT((s0.base.R - want.R).norm(), 1e-12);
    EXPECT_LT((s0.base.p - (c.point(0) - 12 * x)).norm(), 1e-12);
  }
  EXPECT_NEAR(m.path().length(), 12 + c.length(), 1e-9);
  for (double t = 0; t <= m.duration() + 1.0001; t += 0.1) {
    const Motion::Sample s = m.At(t);
    const double e = std::min(1.5 * t, 12.0);
    EXPECT_NEAR(s.insertion, e, 1e-12) << t;
    EXPECT_NEAR(m.Insertion(t), e, 1e-12) << t;
    // the curve starts at the base; the base moves by the insertion along its x axis
    EXPECT_EQ(s.curve.point(0), s.base.p) << t;
    EXPECT_LT((s.base.p - s0.base.p - e * x).norm(), 1e-12) << t;
    EXPECT_EQ(s.base.R, s0.base.R) << t;
    EXPECT_LT((s.curve.tangent(0) - x).norm(), 1e-12) << t;
    // every point on the fixed path: exactly on its polyline, and on the t = 0 sample's to
    // within a chord's sagitta (curvature at most 0.08 at spacing 0.02: 4e-6)
    double worst = 0, worst0 = 0;
    for (const V3& p : s.curve.points()) {
      worst = std::max(worst, m.path().Nearest(p).distance);
      worst0 = std::max(worst0, s0.curve.Nearest(p).distance);
    }
    EXPECT_LT(worst, 1e-9) << t;
    EXPECT_LT(worst0, 1e-5) << t;
    EXPECT_NEAR(s.curve.length(), 12 + c.length() - e, 1e-4) << t;
    EXPECT_LE(s.curve.arc(1), 0.02 + 1e-12);
    ExpectValid(s.curve);
  }
  // the end of travel: the base at the path's own start, the curve the scenario's, its far end
  // the path's end
  const Motion::Sample end = m.At(m.duration());
  EXPECT_DOUBLE_EQ(end.insertion, 12);
  EXPECT_LT((end.base.p - c.point(0)).norm(), 1e-12);
  EXPECT_EQ(end.curve.points().back(), c.points().back());
  EXPECT_NEAR(end.curve.length(), c.length(), 1e-4);
  for (int i = 0; i < end.curve.size(); i += 50) EXPECT_LT(c.Nearest(end.curve.point(i)).distance, 1e-9);
}

TEST(Motion, FollowTheLeaderMinimumJerkStartsAndStopsAtRest) {
  const Backbone c = BezierBackbone(kPath, 0.02);
  MotionSpec spec = FollowSpec();
  spec.profile = "minimum_jerk";
  const Motion m(spec, c, TangentBase(c), kRobot);
  EXPECT_DOUBLE_EQ(m.duration(), 8);
  EXPECT_EQ(m.Insertion(0), 0);
  EXPECT_NEAR(m.Insertion(4), 6, 1e-12);
  EXPECT_DOUBLE_EQ(m.Insertion(8), 12);
  EXPECT_DOUBLE_EQ(m.Insertion(20), 12);
  const double dt = 1e-4;
  EXPECT_LT(m.Insertion(dt) / dt, 1e-6);                    // at rest at the start
  EXPECT_LT((12 - m.Insertion(8 - dt)) / dt, 1e-6);         // and at the end
  EXPECT_NEAR((m.Insertion(4 + dt) - m.Insertion(4 - dt)) / (2 * dt), 1.875 * 1.5, 1e-6);  // peak
  for (double t = 0; t < 8; t += 0.05) EXPECT_LE(m.Insertion(t), m.Insertion(t + 0.05));
}

TEST(Motion, FollowTheLeaderNeedsTheBaseAlongTheCurve) {
  const Backbone c = BezierBackbone(kPath, 0.02);
  Pose off = TangentBase(c);
  off.p += V3(0, 0.1, 0);
  try {
    Motion(FollowSpec(), c, off, kRobot);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("base: the base (0, 0.1, 0) is not at the curve's first point", 0), 0u) << e.what();
  }
  Pose turned = TangentBase(c);
  turned.R = AxisRotation(V3::UnitZ(), 0.2) * turned.R;
  try {
    Motion(FollowSpec(), c, turned, kRobot);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("base.align"), std::string::npos) << e.what();
  }
}

// the signed turn (about `axis`) between chords i-1 and i, per unit arc length
double DiscreteCurvature(const Backbone& c, int i, const V3& axis) {
  const V3 a = (c.point(i) - c.point(i - 1)).normalized(), b = (c.point(i + 1) - c.point(i)).normalized();
  return std::atan2(a.cross(b).dot(axis), a.dot(b)) / (0.5 * (c.arc(i + 1) - c.arc(i - 1)));
}

MotionSpec WaveSpec() {
  MotionSpec m;
  m.type = "serpenoid";
  m.amplitude = 0.3;
  m.wavelength = 12;
  m.frequency_hz = 0.5;
  m.spacing = 0.02;
  return m;
}

TEST(Motion, SerpenoidCurvatureIsTheTravellingWave) {
  const Backbone c = BezierBackbone(kPath, 0.02);
  Pose base;
  base.R = AxisRotation(V3(1, 2, 3).normalized(), 0.7);
  base.p = V3(1, -2, 3);
  const MotionSpec spec = WaveSpec();
  const Motion m(spec, c, base, kRobot);
  ASSERT_TRUE(m.moving());
  EXPECT_TRUE(m.periodic());
  EXPECT_DOUBLE_EQ(m.duration(), 2);
  const double k = 2 * M_PI / 12, omega = 2 * M_PI * 0.5;
  for (double t : {0.0, 0.3, 1.1, 7.9}) {
    const Motion::Sample s = m.At(t);
    ExpectValid(s.curve);
    EXPECT_EQ(s.curve.point(0), base.p);
    EXPECT_LT((s.curve.tangent(0) - base.R.col(0)).norm(), 1e-12);
    EXPECT_EQ(s.base.p, base.p);
    EXPECT_GE(s.curve.length(), kRobot);
    EXPECT_NEAR(s.curve.length(), kRobot * (1 + Motion::kSerpenoidLengthMargin), 1e-6);
    double plane = 0, curvature = 0, heading = 0;
    for (int i = 1; i + 1 < s.curve.size(); ++i) {
      const double si = s.curve.arc(i);
      curvature = std::max(curvature, std::abs(DiscreteCurvature(s.curve, i, base.R.col(2)) - 0.3 * std::sin(omega * t - k * si)));
      // the heading against its closed form, theta(s) = alpha / k (cos(omega t - k s) - cos(omega t))
      const V3 tb = base.R.transpose() * s.curve.tangent(i);
      const double theta = 0.3 / k * (std::cos(omega * t - k * si) - std::cos(omega * t));
      heading = std::max(heading, std::abs(std::remainder(std::atan2(tb.y(), tb.x()) - theta, 2 * M_PI)));
    }
    for (const V3& p : s.curve.points()) plane = std::max(plane, std::abs((base.R.transpose() * (p - base.p)).z()));
    EXPECT_LT(curvature, 1e-6) << t;
    EXPECT_LT(heading, 1e-4) << t;
    EXPECT_LT(plane, 1e-12) << t;  // the base's x-y plane
  }
  // one period later, the same curve
  const Motion::Sample a = m.At(0.3), b = m.At(2.3);
  for (int i = 0; i < a.curve.size(); ++i) ASSERT_LT((a.curve.point(i) - b.curve.point(i)).norm(), 1e-9);
  // the wave travels: the curve changes in between
  EXPECT_GT((m.At(0.8).curve.points().back() - a.curve.points().back()).norm(), 0.5);
}

TEST(Motion, SpatialSerpenoidPitchesOutOfThePlane) {
  const Backbone c = BezierBackbone(kPath, 0.02);
  const Pose base = TangentBase(c);
  MotionSpec spec = WaveSpec();
  spec.spatial = true;
  spec.pitch_amplitude = 0.2;
  spec.pitch_phase = 90 * kDeg;
  const Motion m(spec, c, base, kRobot);
  const double k = 2 * M_PI / 12, omega = 2 * M_PI * 0.5;
  for (double t : {0.0, 0.6, 1.5}) {
    const Motion::Sample s = m.At(t);
    ExpectValid(s.curve);
    EXPECT_EQ(s.curve.point(0), base.p);
    EXPECT_GE(s.curve.length(), kRobot);
    double plane = 0, curvature = 0;
    for (int i = 1; i + 1 < s.curve.size(); ++i) {
      const double si = s.curve.arc(i);
      const V3 a = (s.curve.point(i) - s.curve.point(i - 1)).normalized();
      const V3 b = (s.curve.point(i + 1) - s.curve.point(i)).normalized();
      const double turn = std::acos(std::clamp(a.dot(b), -1.0, 1.0)) / 0.02;
      const double want = std::hypot(0.3 * std::sin(omega * t - k * si), 0.2 * std::sin(omega * t - k * si + M_PI / 2));
      curvature = std::max(curvature, std::abs(turn - want));
    }
    for (const V3& p : s.curve.points()) plane = std::max(plane, std::abs((base.R.transpose() * (p - base.p)).z()));
    EXPECT_LT(curvature, 1e-4) << t;
    EXPECT_GT(plane, 0.5) << t;  // leaves the base's x-y plane
  }
}

TEST(Motion, MorphBlendsFromTheCurveToTheTarget) {
  // a simple case: a straight line turning about its start, the end's y monotone in t
  const Backbone a = BezierBackbone({{0, 0, 0}, {20, 0, 0}}, 0.02);
  MotionSpec spec;
  spec.type = "morph";
  spec.spacing = 0.02;
  spec.duration = 2;
  spec.to.type = "bezier";
  spec.to.points = {{0, 0, 0}, {20, 5, 0}};
  spec.to.spacing = 0.02;
  const Motion line(spec, a, TangentBase(a), kRobot);
  EXPECT_DOUBLE_EQ(line.duration(), 2);
  double last = -1;
  for (double t = 0; t <= 2.5; t += 0.05) {
    const Motion::Sample s = line.At(t);
    ExpectValid(s.curve);
    EXPECT_EQ(s.curve.point(0), V3::Zero());
    const double y = s.curve.points().back().y();
    EXPECT_GE(y, last) << t;
    EXPECT_NEAR(y, 5 * MinimumJerk(t / 2), 1e-9) << t;
    last = y;
  }
  EXPECT_EQ(line.At(0).curve.points().back(), V3(20, 0, 0));
  EXPECT_EQ(line.At(2).curve.points().back(), V3(20, 5, 0));

  // two Bezier curves: t = 0 the first, t >= duration the second, within the resampling's
  // tolerance (a chord's sagitta)
  const Backbone from = BezierBackbone(kPath, 0.02);
  spec.to.points = {{0, 0, 0}, {10, 0, 0}, {14, -8, -3}, {22, -12, -6}, {30, -10, -6}};
  const Backbone to = BezierBackbone(spec.to.points, 0.02);
  const Motion m(spec, from, TangentBase(from), kRobot);
  auto off = [](const Backbone& s, const Backbone& ref) {
    double worst = 0;
    for (const V3& p : s.points()) worst = std::max(worst, ref.Nearest(p).distance);
    for (const V3& p : ref.points()) worst = std::max(worst, s.Nearest(p).distance);
    return worst;
  };
  EXPECT_LT(off(m.At(0).curve, from), 1e-5);
  EXPECT_NEAR(m.At(0).curve.length(), from.length(), 1e-4);
  EXPECT_LT(off(m.At(2).curve, to), 1e-5);
  EXPECT_LT(off(m.At(9).curve, to), 1e-5);
  EXPECT_NEAR(m.At(2).curve.length(), to.length(), 1e-4);
  const double mid = off(m.At(1).curve, from);
  EXPECT_GT(mid, 1);
  EXPECT_GT(off(m.At(1).curve, to), 1);
  for (double t = 0; t <= 2; t += 0.1) {
    const Motion::Sample s = m.At(t);
    ExpectValid(s.curve);
    EXPECT_EQ(s.curve.point(0), from.point(0));
    EXPECT_LE(s.curve.arc(1), 0.02 + 1e-12);
  }
}

TEST(Motion, MorphTargetMustStartAtTheCurvesStart) {
  const Backbone from = BezierBackbone(kPath, 0.02);
  MotionSpec spec;
  spec.type = "morph";
  spec.to.type = "bezier";
  spec.to.points = {{0, 1, 0}, {20, 5, 0}};
  try {
    Motion(spec, from, TangentBase(from), kRobot);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("curve.motion.to: starts at (0, 1, 0)"), std::string::npos) << e.what();
  }
  // running back on itself: the blend would fold
  spec.to.points = {{0, 0, 0}, {-20, 0, 0}};
  EXPECT_THROW(Motion(spec, BezierBackbone({{0, 0, 0}, {20, 0, 0}}, 0.02), Pose{}, kRobot), std::invalid_argument);
}

TEST(Motion, TipPathFollowsItsBezierWithMinimumJerkTiming) {
  const Backbone c = BezierBackbone(kPath, 0.02);
  MotionSpec spec;
  spec.type = "tip_path";
  spec.duration = 3;
  spec.control_points = {{31, 15, 9}, {30, 18, 9}, {27, 20, 7}};
  const Motion m(spec, c, TangentBase(c), kRobot);
  EXPECT_DOUBLE_EQ(m.duration(), 3);
  const Motion::Sample s0 = m.At(0), s1 = m.At(3), s2 = m.At(10), half = m.At(1.5);
  EXPECT_TRUE(s0.has_tip);
  EXPECT_LT((s0.tip - spec.control_points.front()).norm(), 1e-12);
  EXPECT_LT((s1.tip - spec.control_points.back()).norm(), 1e-12);
  EXPECT_LT((s2.tip - spec.control_points.back()).norm(), 1e-12);
  EXPECT_LT((half.tip - BezierPoint(spec.control_points, 0.5)).norm(), 1e-12);
  EXPECT_EQ(half.curve.points(), c.points());  // the curve stays
  EXPECT_EQ(half.insertion, 0);
}

// this thread's CPU time (s): a loaded machine's waiting left out
double ThreadSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// At's cost on the 24-joint snake's curves (36 units at spacing 0.02): printed, and bounded by
// two resamplings of the scenario's curve measured in the same run (a ratio, so that a loaded
// machine or a sanitizer build does not fail it: 0.3-0.6 in Release, 0.6-0.75 under ASan)
TEST(Motion, AtIsCheapEnoughForTheControlLoop) {
  const Backbone c = BezierBackbone(kPath, 0.02);
  const Pose base = TangentBase(c);
  MotionSpec morph;
  morph.type = "morph";
  morph.spacing = 0.02;
  morph.to.type = "bezier";
  morph.to.points = {{0, 0, 0}, {10, 0, 0}, {14, -8, -3}, {22, -12, -6}, {30, -10, -6}};
  MotionSpec wave = WaveSpec();
  wave.spatial = true;
  wave.pitch_amplitude = 0.2;
  MotionSpec tip;
  tip.type = "tip_path";
  tip.control_points = {{31, 15, 9}, {27, 20, 7}};
  double resample_us = 0;
  {
    // the yardstick: one resampling of the scenario's curve (what a static solve's curve costs)
    const double t0 = ThreadSeconds();
    size_t points = 0;
    for (int i = 0; i < 50; ++i) points += c.Resampled(0.02 + 1e-9 * i).size();
    resample_us = (ThreadSeconds() - t0) * 1e6 / 50;
    std::cout << "Backbone::Resampled: " << resample_us << " us CPU, " << points / 50 << " points\n";
  }
  for (const MotionSpec& spec : {FollowSpec(), WaveSpec(), wave, morph, tip}) {
    const Motion m(spec, c, base, kRobot);
    const int calls = 200;
    size_t points = 0;
    const double t0 = ThreadSeconds();
    for (int i = 0; i < calls; ++i) points += m.At(0.01 * i).curve.size();
    const double us = (ThreadSeconds() - t0) * 1e6 / calls;
    std::cout << spec.type << (spec.spatial ? " (spatial)" : "") << ": " << us << " us CPU per At, "
              << points / calls << " points\n";
    EXPECT_LT(us, 2 * resample_us) << spec.type;
  }
}

// ---- the scenario keys ----

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string Head() {
  return "model: " + test::Source("models/scene.xml") + "\n";
}

const char* kBezier =
    "curve:\n"
    "  type: bezier\n"
    "  control_points: [[0, 0, 0], [10, 0, 0], [16, 4, 1], [20, 10, 4], [25, 15, 7], [32, 15, 9]]\n"
    "  spacing: 0.02\n";

TEST(MotionScenario, OneScenarioPerTypeLoads) {
  {
    const Scenario s = LoadScenario(Write("ftl.yaml", Head() + kBezier +
                                                          "  motion: {type: follow_the_leader, speed: 1.5, travel: 12}\n"
                                                          "control: {rate_hz: 200}\n"));
    EXPECT_EQ(s.motion.type, "follow_the_leader");
    EXPECT_EQ(s.motion.speed, 1.5);
    EXPECT_EQ(s.motion.travel, 12);
    EXPECT_EQ(s.motion.profile, "constant");
    EXPECT_EQ(s.motion.spacing, 0.02);
    EXPECT_EQ(s.control.rate_hz, 200);
    const Backbone c = BuildCurve(s);
    const Motion m = BuildMotion(s, c, BuildBase(s, c, Pose{}), kRobot);
    EXPECT_TRUE(m.moving());
    EXPECT_DOUBLE_EQ(m.duration(), 8);
  }
  {
    const Scenario s = LoadScenario(Write("wave.yaml", Head() + kBezier +
                                                           "  motion:\n    type: serpenoid\n    amplitude: 0.3\n"
                                                           "    wavelength: 12\n    frequency_hz: 0.5\n    spatial: true\n"
                                                           "    pitch_amplitude: 0.1\n    pitch_phase_deg: 45\n"));
    EXPECT_EQ(s.motion.type, "serpenoid");
    EXPECT_EQ(s.motion.amplitude, 0.3);
    EXPECT_EQ(s.motion.wavelength, 12);
    EXPECT_EQ(s.motion.frequency_hz, 0.5);
    EXPECT_TRUE(s.motion.spatial);
    EXPECT_EQ(s.motion.pitch_amplitude, 0.1);
    EXPECT_NEAR(s.motion.pitch_phase, M_PI / 4, 1e-15);
    EXPECT_EQ(s.control.rate_hz, 100);  // the default
    const Backbone c = BuildCurve(s);
    EXPECT_DOUBLE_EQ(BuildMotion(s, c, BuildBase(s, c, Pose{}), kRobot).duration(), 2);
  }
  {
    const Scenario s = LoadScenario(Write("morph.yaml", Head() + kBezier +
                                                            "  motion:\n    type: morph\n    duration: 3\n"
                                                            "    to: {type: polyline, points: [[0, 0, 0], [10, 0, 0], [20, -5, 0]]}\n"));
    EXPECT_EQ(s.motion.type, "morph");
    EXPECT_EQ(s.motion.duration, 3);
    EXPECT_EQ(s.motion.to.type, "polyline");
    EXPECT_EQ(s.motion.to.points.size(), 3u);
    EXPECT_EQ(s.motion.to.spacing, 0.02);  // the curve's
    const Backbone c = BuildCurve(s);
    const Motion m = BuildMotion(s, c, BuildBase(s, c, Pose{}), kRobot);
    EXPECT_NEAR(m.At(3).curve.points().back().y(), -5, 1e-12);
  }
  {
    const Scenario s = LoadScenario(Write("tip.yaml", Head() + kBezier +
                                                          "  motion: {type: tip_path, duration: 4, control_points: "
                                                          "[[31, 15, 9], [30, 18, 9], [27, 20, 7]]}\n"));
    EXPECT_EQ(s.motion.type, "tip_path");
    EXPECT_EQ(s.motion.control_points.size(), 3u);
    const Backbone c = BuildCurve(s);
    const Motion m = BuildMotion(s, c, BuildBase(s, c, Pose{}), kRobot);
    EXPECT_EQ(m.At(4).tip, V3(27, 20, 7));
  }
  {
    // no motion: exactly as before
    const Scenario s = LoadScenario(Write("static.yaml", Head() + kBezier));
    EXPECT_EQ(s.motion.type, "");
    const Backbone c = BuildCurve(s);
    EXPECT_FALSE(BuildMotion(s, c, BuildBase(s, c, Pose{}), kRobot).moving());
    EXPECT_EQ(c.points(), BezierBackbone(kPath, 0.02).points());
  }
}

TEST(MotionScenario, ShippedScenariosLoadAsBefore) {
  for (const char* name : {"paper_2d", "paper_3d", "planar_wave", "snake48_helix", "tip_move"}) {
    const Scenario s = LoadScenario(test::Source(std::string("scenarios/") + name + ".yaml"));
    EXPECT_EQ(s.motion.type, "") << name;
    EXPECT_EQ(s.control.rate_hz, 100) << name;
  }
}

struct Bad {
  const char* name;
  std::string motion;  // the curve.motion block and anything after it
  const char* fragment;
};

TEST(MotionScenario, BadInputsNameTheKey) {
  const std::vector<Bad> bad = {
      {"unknown_key", "  motion: {type: follow_the_leader, speed: 1, travel: 2, sped: 3}\n", "curve.motion.sped: unknown key"},
      {"other_types_key", "  motion: {type: follow_the_leader, speed: 1, travel: 2, amplitude: 3}\n",
       "curve.motion.amplitude: unknown key"},
      {"negative_speed", "  motion: {type: follow_the_leader, speed: -1.5, travel: 12}\n",
       "curve.motion.speed: value -1.5 out of range (0, 1000]"},
      {"speed_word", "  motion: {type: follow_the_leader, speed: fast, travel: 12}\n", "curve.motion.speed: 'fast' is not a number"},
      {"missing_travel", "  motion: {type: follow_the_leader, speed: 1.5}\n", "curve.motion.travel: missing"},
      {"bad_profile", "  motion: {type: follow_the_leader, speed: 1.5, travel: 12, profile: jerky}\n",
       "curve.motion.profile: 'jerky' is not one of"},
      {"missing_type", "  motion: {speed: 1.5, travel: 12}\n", "curve.motion.type: missing"},
      {"bad_type", "  motion: {type: wiggle}\n", "curve.motion.type: 'wiggle' is not one of"},
      {"not_a_map", "  motion: follow_the_leader\n", "curve.motion: expected a mapping"},
      {"nan_amplitude", "  motion: {type: serpenoid, amplitude: .nan, wavelength: 12, frequency_hz: 0.5}\n",
       "curve.motion.amplitude: value '.nan' is not finite"},
      {"inf_wavelength", "  motion: {type: serpenoid, amplitude: 0.3, wavelength: .inf, frequency_hz: 0.5}\n",
       "curve.motion.wavelength: value '.inf' is not finite"},
      {"zero_frequency", "  motion: {type: serpenoid, amplitude: 0.3, wavelength: 12, frequency_hz: 0}\n",
       "curve.motion.frequency_hz: value 0 out of range (0, 100]"},
      {"pitch_not_spatial", "  motion: {type: serpenoid, amplitude: 0.3, wavelength: 12, frequency_hz: 1, pitch_amplitude: 0.1}\n",
       "curve.motion.pitch_amplitude: only with spatial: true"},
      {"spatial_no_pitch", "  motion: {type: serpenoid, amplitude: 0.3, wavelength: 12, frequency_hz: 1, spatial: true}\n",
       "curve.motion.pitch_amplitude: missing"},
      {"spatial_word", "  motion: {type: serpenoid, amplitude: 0.3, wavelength: 12, frequency_hz: 1, spatial: maybe}\n",
       "curve.motion.spatial: expected true or false"},
      {"morph_elsewhere", "  motion: {type: morph, duration: 2, to: {type: bezier, control_points: [[0, 1, 0], [20, 5, 0]]}}\n",
       "curve.motion.to: starts at (0, 1, 0), not at the curve's first point (0, 0, 0)"},
      {"morph_no_to", "  motion: {type: morph, duration: 2}\n", "curve.motion.to: missing"},
      {"morph_to_key", "  motion: {type: morph, duration: 2, to: {type: bezier, control_points: [[0, 0, 0], [2, 0, 0]], motion: 1}}\n",
       "curve.motion.to.motion: unknown key"},
      {"morph_to_nan", "  motion: {type: morph, duration: 2, to: {type: bezier, control_points: [[0, 0, 0], [2, .nan, 0]]}}\n",
       "curve.motion.to.control_points[1][1]: value '.nan' is not finite"},
      {"morph_duration_negative", "  motion: {type: morph, duration: -2, to: {type: bezier, control_points: [[0, 0, 0], [2, 0, 0]]}}\n",
       "curve.motion.duration: value -2 out of range (0, 3600]"},
      {"tip_one_point", "  motion: {type: tip_path, duration: 2, control_points: [[1, 2, 3]]}\n",
       "curve.motion.control_points: a Bezier path needs at least 2 control points"},
      {"tip_no_duration", "  motion: {type: tip_path, control_points: [[1, 2, 3], [2, 2, 3]]}\n", "curve.motion.duration: missing"},
      {"tip_and_targets", "  motion: {type: tip_path, duration: 2, control_points: [[1, 2, 3], [2, 2, 3]]}\n"
                          "sim: {duration: 8, tip_targets: [{time: 4, pos: [1, 2, 3]}]}\n",
       "sim.tip_targets: not with curve.motion type tip_path"},
      {"ftl_base_pos", "  motion: {type: follow_the_leader, speed: 1.5, travel: 12}\nbase: {pos: [0, 0, 0]}\n",
       "base.pos: not with curve.motion type follow_the_leader"},
      {"rate_zero", "control: {rate_hz: 0}\n", "control.rate_hz: value 0 out of range (0, 10000]"},
      {"rate_nan", "control: {rate_hz: .NaN}\n", "control.rate_hz: value '.NaN' is not finite"},
      {"rate_huge", "control: {rate_hz: 20000}\n", "control.rate_hz: value 20000 out of range (0, 10000]"},
      {"control_key", "control: {rate: 200}\n", "control.rate: unknown key"},
      {"control_list", "control: [200]\n", "control: expected a mapping"},
  };
  for (const Bad& b : bad) {
    const std::string path = Write(std::string("bad_") + b.name + ".yaml", Head() + kBezier + b.motion);
    try {
      LoadScenario(path);
      ADD_FAILURE() << b.name << ": loaded";
    } catch (const ScenarioError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(b.fragment), std::string::npos) << b.name << ": " << msg;
      EXPECT_EQ(msg.rfind(path + ":", 0), 0u) << b.name << ": " << msg;  // the file (and its line) first
      EXPECT_EQ(msg.find('\n'), std::string::npos) << b.name << ": " << msg;
    }
  }
}

TEST(MotionScenario, AWaveTheSpacingCannotResolveIsRejected) {
  const std::string path = Write("wave_unresolved.yaml", Head() +
                                                             "curve:\n  type: bezier\n  control_points: [[0, 0, 0], [30, 0, 0]]\n"
                                                             "  spacing: 0.1\n"
                                                             "  motion: {type: serpenoid, amplitude: 9, wavelength: 12, frequency_hz: 1}\n");
  try {
    LoadScenario(path);
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find(":6: curve.motion.amplitude: curvature 9 at curve.spacing 0.1 turns by 0.9 rad"),
              std::string::npos)
        << e.what();
  }
}

TEST(MotionScenario, BuildMotionNamesTheFileAndKey) {
  // align: x with a curve that does not start along x: the lead-in would kink
  const std::string path = Write("kink.yaml", Head() +
                                                  "curve:\n  type: bezier\n  control_points: [[0, 0, 0], [8, 8, 0], [16, 0, 0], [30, 0, 0]]\n"
                                                  "  motion: {type: follow_the_leader, speed: 1, travel: 5}\n"
                                                  "base: {align: x}\n");
  const Scenario s = LoadScenario(path);
  const Backbone c = BuildCurve(s);
  try {
    BuildMotion(s, c, BuildBase(s, c, Pose{}), kRobot);
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": base.align: ", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace hyperfit
