// Method::kWholeBody through the scheme (Scheme::Solve and Scheme::Track): robot-made curves
// reached, the paper's curves below their bars with every module starting where the one before
// ends, the same q on any thread count, bounded control ticks, the method's name in a scenario.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "hyperfit/curve/robot_made.h"
#include "hyperfit/io/scenario.h"
#include "hyperfit/scheme/scheme.h"
#include "test_util.h"

namespace hyperfit {
namespace {

constexpr double kSpacing = 0.02;           // the shipped scenarios' curve spacing
constexpr int kCurvesPerAmplitude = 6;      // robot-made curves per amplitude (a few ms each)
constexpr double kReached = 1e-6;           // a robot-made curve's optimum is RMS 0, tip on it
constexpr double kContinuity = 1e-9;        // a module's end vs the next module's start
constexpr int kTicks = 10;                  // control ticks of the swaying curve
constexpr double kTickJointStep = 5 * kDeg;  // a tick moves no joint further (200 Hz, slow sway)
constexpr double kTickRmsSlack = 0.02;      // a tick's shape stays this near a cold solve's

SchemeParams WholeBodyParams(int threads) {
  SchemeParams p = test::BoltedParams(threads);
  p.method = Method::kWholeBody;
  return p;
}

// each module's own forward kinematics from its junction frame reaches the next junction frame,
// and the first junction is the robot's base frame
void ExpectContinuous(const Chain& chain, const SchemeResult& r, int nm) {
  ASSERT_EQ(static_cast<int>(r.junctions.size()), r.segmentation.full + 1);
  const Pose base = r.base * chain.root_offset();
  EXPECT_LE((r.junctions[0].frame.p - base.p).norm(), kContinuity);
  EXPECT_LE(RotationAngle(r.junctions[0].frame.R, base.R), kContinuity);
  for (int j = 0; j + 1 < static_cast<int>(r.junctions.size()); ++j) {
    const Chain sub = chain.Sub(j * nm, nm);
    ChainData d(sub);
    ForwardKinematics(sub, r.junctions[j].frame, r.q.data() + j * nm, &d);
    const Pose& next = r.junctions[j + 1].frame;
    EXPECT_LE((d.frames.back().p - next.p).norm(), kContinuity) << "junction " << j + 1;
    EXPECT_LE(RotationAngle(d.frames.back().R, next.R), kContinuity) << "junction " << j + 1;
    EXPECT_LE(r.modules[j].junction_pos_error, kContinuity) << "module " << j;
    EXPECT_LE(r.modules[j].junction_rot_error, kContinuity) << "module " << j;
  }
}

// the shape RMS of all link ends against the whole curve (a robot-made curve's optimum: 0)
double WholeCurveRms(const Chain& chain, const SchemeResult& r, const Backbone& curve) {
  return MeasureShape(chain, r.base, r.q.data(), curve, curve.length(), chain.joints(), false).rms;
}

// every joint within its limits, every moving module's controller did work and says so
void ExpectSound(const Chain& chain, const SchemeResult& r) {
  for (int i = 0; i < chain.joints(); ++i) {
    EXPECT_GE(r.q[i], chain.lower(i)) << "joint " << i;
    EXPECT_LE(r.q[i], chain.upper(i)) << "joint " << i;
  }
  ASSERT_EQ(r.modules.size(), r.segmentation.kinds.size());
  ASSERT_EQ(r.load.modules.size(), r.modules.size());
  for (int j = 0; j < r.segmentation.controlled(); ++j) {
    EXPECT_EQ(r.modules[j].solution.status, SolveStatus::kConverged) << "module " << j;
    EXPECT_GT(r.load.modules[j].cpu_seconds, 0) << "module " << j;
    EXPECT_GT(r.load.modules[j].evaluations, 0) << "module " << j;
  }
  EXPECT_GT(r.load.main.cpu_seconds, 0);
}

TEST(WholeBodyMethod, NameRoundTrips) {
  EXPECT_EQ(ParseMethod("wholebody"), Method::kWholeBody);
  EXPECT_STREQ(ToString(Method::kWholeBody), "wholebody");
  EXPECT_TRUE(PipelineOf(Method::kWholeBody).wholebody);
  EXPECT_FALSE(PipelineOf(Method::kModular).wholebody);
}

TEST(WholeBodyMethod, RobotMadeCurvesReachTheirOwnShape) {
  const Chain chain = test::Snake24();
  Scheme scheme(chain, WholeBodyParams(1));
  for (const double amplitude : {10.0, 25.0, 45.0}) {
    for (int c = 0; c < kCurvesPerAmplitude; ++c) {
      std::mt19937_64 rng(100 + c);
      const std::vector<double> q = RandomJoints(chain, amplitude * kDeg, rng);
      const RobotMadeCurve made = RobotMadeBackbone(chain, chain.model_base(), q, kSpacing);
      const SchemeResult r = scheme.Solve(made.curve, made.base);
      EXPECT_EQ(r.method, Method::kWholeBody);
      // the generating configuration itself: RMS 0 on the whole curve; the scheme's measure
      // (the curve up to Eq. 1's covered arc, shorter than the spline through the link ends)
      // gives it more than 0, and the answer must score no worse
      const double covered = r.segmentation.covered_length;
      const double made_measured =
          MeasureShape(chain, made.base, made.q.data(), made.curve, covered, r.shape.points, false).rms;
      EXPECT_LE(WholeCurveRms(chain, r, made.curve), kReached) << amplitude << " deg, curve " << c;
      EXPECT_LE(r.shape.rms, made_measured + kReached) << amplitude << " deg, curve " << c;
      EXPECT_LE(r.tip_error, kReached) << amplitude << " deg, curve " << c;
      EXPECT_TRUE(r.all_met) << amplitude << " deg, curve " << c;
      ExpectSound(chain, r);
      ExpectContinuous(chain, r, 8);
    }
  }
}

struct PaperCase {
  Scenario scenario;
  Chain chain;
  Backbone curve;
  Pose base;
};

PaperCase Paper(const std::string& name) {
  PaperCase p{LoadScenario(test::Source("scenarios/" + name + ".yaml")), test::Snake24(), Backbone(), Pose()};
  p.curve = BuildCurve(p.scenario);
  p.base = BuildBase(p.scenario, p.curve, p.chain.model_base());
  return p;
}

TEST(WholeBodyMethod, PaperCurvesBeatTheBarWithContinuousModules) {
  // the bars: 0.078 and 0.165 (the whole-body solver measured 0.0725 and 0.1382 on its own)
  for (const auto& [name, bar] : {std::pair<std::string, double>{"paper_2d", 0.078}, {"paper_3d", 0.165}}) {
    const PaperCase p = Paper(name);
    SchemeParams sp = p.scenario.scheme;
    sp.method = Method::kWholeBody;
    Scheme scheme(p.chain, sp);
    const SchemeResult r = scheme.Solve(p.curve, p.base);
    EXPECT_LE(r.shape.rms, bar) << name;
    EXPECT_GT(r.shape.points, 0) << name;
    EXPECT_TRUE(r.all_met) << name;
    EXPECT_LE(r.tip_error, kReached) << name;
    ExpectSound(p.chain, r);
    ExpectContinuous(p.chain, r, sp.module_joints);
  }
}

TEST(WholeBodyMethod, ThreadCountDoesNotChangeTheAnswer) {
  for (const std::string name : {"paper_2d", "paper_3d"}) {
    const PaperCase p = Paper(name);
    const SchemeResult a = Scheme(p.chain, WholeBodyParams(1)).Solve(p.curve, p.base);
    const SchemeResult b = Scheme(p.chain, WholeBodyParams(2)).Solve(p.curve, p.base);
    EXPECT_EQ(a.q, b.q) << name;  // bit for bit
    EXPECT_EQ(a.shape.rms, b.shape.rms) << name;
  }
}

TEST(WholeBodyMethod, TicksStayNearAndOnTheCurve) {
  // the paper's 3-D curve swaying at 200 Hz: each tick a few whole-body rounds from the last q
  const PaperCase p = Paper("paper_3d");
  Scheme scheme(p.chain, WholeBodyParams(1));
  SchemeResult r = scheme.Solve(test::SwayingCurve(0), p.base);
  for (int tick = 1; tick <= kTicks; ++tick) {
    const Backbone curve = test::SwayingCurve(tick);
    const std::vector<double> before = r.q;
    r = scheme.Track(curve, p.base, r);
    EXPECT_TRUE(r.warm) << "tick " << tick;
    EXPECT_EQ(r.tick, tick);
    double change = 0;
    for (size_t i = 0; i < r.q.size(); ++i) change = std::max(change, std::abs(r.q[i] - before[i]));
    EXPECT_LE(change, kTickJointStep) << "tick " << tick;
    EXPECT_LE(r.tip_error, kReached) << "tick " << tick;
    ExpectContinuous(p.chain, r, 8);
    scheme.Measure(curve, &r, false);
    const SchemeResult cold = Scheme(p.chain, WholeBodyParams(1)).Solve(curve, p.base);
    EXPECT_LE(r.shape.rms, cold.shape.rms + kTickRmsSlack) << "tick " << tick;
  }
}

// a straight curve (every start singular), curves that are legal but awkward (a tight 3-D
// spiral, cusp-like turns) and one shorter than a module: finite answers within the limits
TEST(WholeBodyMethod, DegenerateCurvesGiveFiniteAnswers) {
  const Chain chain = test::Snake24();
  const std::vector<std::vector<Eigen::Vector3d>> curves = {
      {{0, 0, 0}, {40, 0, 0}},
      {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0}, {0, 2, 0}, {8, 2, 0}, {8, 8, 5}},
      {{0, 0, 0}, {30, 0, 0}, {30, 0.5, 0}, {0, 0.5, 0}, {0, 1, 0}, {30, 1, 0}},
      {{0, 0, 0}, {5, 5, 5}, {-5, 5, -5}, {5, -5, 5}, {-5, -5, -5}, {20, 0, 0}, {40, 10, 0}},
      {{0, 0, 0}, {4, 2, 0}, {8, 0, 1}},
  };
  Scheme scheme(chain, WholeBodyParams(1));
  for (size_t c = 0; c < curves.size(); ++c) {
    const Backbone curve = BezierBackbone(curves[c], kSpacing);
    Pose base;  // the root body at the curve's start, along its tangent
    base.p = curve.point(0);
    base.R = MinimalRotation(Eigen::Vector3d::UnitX(), curve.tangent(0));
    const SchemeResult r = scheme.Solve(curve, base);
    ASSERT_EQ(static_cast<int>(r.q.size()), chain.joints()) << "curve " << c;
    for (int i = 0; i < chain.joints(); ++i) {
      EXPECT_TRUE(std::isfinite(r.q[i])) << "curve " << c << " joint " << i;
      EXPECT_GE(r.q[i], chain.lower(i)) << "curve " << c << " joint " << i;
      EXPECT_LE(r.q[i], chain.upper(i)) << "curve " << c << " joint " << i;
    }
    EXPECT_TRUE(std::isfinite(r.shape.rms)) << "curve " << c;
    if (c == 0) {
      EXPECT_LT(r.shape.max, 1e-6);  // the straight robot lies on the straight curve
    }
  }
}

TEST(WholeBodyMethod, ScenarioSelectsIt) {
  // the default of a scenario without scheme.method; `method: modular` selects the fixed junctions
  std::ifstream in(test::Source("scenarios/paper_3d.yaml"));
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  ASSERT_EQ(yaml.find("method:"), std::string::npos);
  const std::string model = "model: ../models/scene.xml";
  ASSERT_NE(yaml.find(model), std::string::npos);
  yaml.replace(yaml.find(model), model.size(), "model: " + test::Source("models/scene.xml"));
  test::TempDir dir;
  std::ofstream(dir / "default.yaml") << yaml;
  EXPECT_EQ(LoadScenario(dir / "default.yaml").scheme.method, Method::kWholeBody);
  const std::string scheme = "scheme:\n";
  ASSERT_NE(yaml.find(scheme), std::string::npos);
  yaml.replace(yaml.find(scheme), scheme.size(), scheme + "  method: modular\n");
  std::ofstream(dir / "modular.yaml") << yaml;
  EXPECT_EQ(LoadScenario(dir / "modular.yaml").scheme.method, Method::kModular);
}

}  // namespace
}  // namespace hyperfit
