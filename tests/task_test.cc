// Module tasks are plain values: bytes and back, and an answer that depends on the task alone.
#include <functional>

#include <gtest/gtest.h>

#include "hyperfit/scheme/choose.h"
#include "hyperfit/scheme/scheme.h"
#include "test_util.h"

namespace hyperfit {
namespace {

using test::kPaper3d;
using test::Snake24;

// the first survey's tasks of the 3-D paper curve, as the scheme builds them
std::vector<ModuleTask> SurveyTasks(const Chain& chain, const Backbone& curve, const SchemeParams& p) {
  Pose X;
  X.R = MinimalRotation(Eigen::Vector3d::UnitX(), curve.tangent(0));
  const Segmentation seg = Segment(chain, curve, X, p);
  const Layers layers = CandidateFrames(curve, seg, FirstCandidates(seg, 4, std::vector<int>(seg.full + 1, 1), 8, true, false));
  const Scheme scheme(chain, p);
  std::vector<ModuleTask> tasks;
  for (int j = 0; j < 3; ++j) tasks.push_back(MakeTask(chain, curve, seg, layers, j, 8, scheme.Settings()));
  return tasks;
}

// the bytes of an answer without its CPU time (the one figure that is not a function of the task)
template <typename T>
std::vector<std::uint8_t> Bytes(T answer) {
  answer.load.cpu_seconds = 0;
  return Encode(answer);
}

TEST(Task, BytesRoundTripExactly) {
  const Chain chain = Snake24();
  const Backbone curve = BezierBackbone(kPaper3d, 0.02);
  for (const ModuleTask& t : SurveyTasks(chain, curve, test::ModularParams())) {
    const std::vector<std::uint8_t> bytes = Encode(t);
    const ModuleTask back = DecodeTask(bytes);
    EXPECT_EQ(Encode(back), bytes);
    ASSERT_EQ(back.chain.joints(), t.chain.joints());
    for (int i = 0; i < t.chain.joints(); ++i) {
      EXPECT_EQ(back.chain.axis(i), t.chain.axis(i));
      EXPECT_EQ(back.chain.link(i).p, t.chain.link(i).p);
      EXPECT_EQ(back.chain.lower(i), t.chain.lower(i));
    }
    ASSERT_EQ(back.stretch.size(), t.stretch.size());
    EXPECT_EQ(back.stretch.points(), t.stretch.points());
    EXPECT_EQ(back.stretch.arcs(), t.stretch.arcs());
    EXPECT_EQ(back.starts.size(), t.starts.size());
    EXPECT_EQ(back.ends.size(), t.ends.size());
  }
}

TEST(Task, AnAnswerDependsOnTheTaskAlone) {
  // each task to bytes and back, answered by a freshly built controller, against the answer of
  // a controller that has answered other tasks before: bit for bit, surveys and solves alike
  const Chain chain = Snake24();
  const Backbone curve = BezierBackbone(kPaper3d, 0.02);
  const std::vector<ModuleTask> tasks = SurveyTasks(chain, curve, test::ModularParams());
  ModuleController used;
  for (const ModuleTask& t : tasks) used.Answer(t);
  int solved = 0;
  for (const ModuleTask& t : tasks) {
    const Survey a = used.Answer(t);
    ModuleController fresh;
    const Survey b = fresh.Answer(DecodeTask(Encode(t)));
    ASSERT_EQ(Bytes(a), Bytes(b)) << "module " << t.index + 1;
    EXPECT_GT(a.tests, 0);
    EXPECT_GT(a.load.evaluations, 0);
    EXPECT_EQ(DecodeSurvey(Encode(a)).edges.size(), a.edges.size());
    // the solve of a reached pair, from the survey's fit and test
    if (a.edges.empty()) continue;
    const Edge& e = a.edges[0];
    const ModuleTask s = Narrow(t, e.start, e.end, a.fits[e.start], e.q);
    const ModuleSolution x = used.Solve(s);
    const ModuleSolution y = ModuleController().Solve(DecodeTask(Encode(s)));
    EXPECT_EQ(Bytes(x), Bytes(y)) << "module " << t.index + 1;
    EXPECT_EQ(x.status, SolveStatus::kConverged);
    EXPECT_EQ(DecodeSolution(Encode(x)).q, x.q);
    // a control tick's solve: seeded by that answer, its link ends' nearest points searched
    // from where they were
    ASSERT_EQ(x.near_arcs.size(), t.chain.joints() - 1);
    ModuleTask tick = s;
    tick.q_fit = tick.q_seed = x.q;
    tick.settings.refine.iterations = 1;
    tick.settings.refine.starts = 0;
    tick.near_arcs = x.near_arcs;
    const ModuleSolution u = used.Solve(tick);
    EXPECT_EQ(Bytes(u), Bytes(ModuleController().Solve(DecodeTask(Encode(tick))))) << "module " << t.index + 1;
    EXPECT_EQ(u.status, SolveStatus::kConverged);
    EXPECT_LE(u.shape_cost, x.shape_cost * (1 + 1e-9));
    ++solved;
  }
  EXPECT_GT(solved, 0);
}

TEST(Task, AFitGivenWithItsStartIsTheSurveysOwn) {
  // the fits a survey made, given back with the same starts: the same answer, bit for bit,
  // without fitting again
  const Chain chain = Snake24();
  const Backbone curve = BezierBackbone(kPaper3d, 0.02);
  for (ModuleTask t : SurveyTasks(chain, curve, test::ModularParams())) {
    const Survey a = ModuleController().Answer(t);
    t.start_fits = a.fits;
    t.start_fits[0].resize(0);  // ... but the first: fitted here
    const Survey b = ModuleController().Answer(DecodeTask(Encode(t)));
    Survey b0 = b;
    b0.load = a.load;
    EXPECT_EQ(Bytes(a), Bytes(b0)) << "module " << t.index + 1;
    EXPECT_LT(b.load.evaluations, a.load.evaluations);
    t.start_fits[1].resize(3);
    EXPECT_THROW(DecodeTask(Encode(t)), std::invalid_argument);  // a fit of the wrong size
  }
}

TEST(Task, MalformedBytesAreRejected) {
  const Chain chain = Snake24();
  const Backbone curve = BezierBackbone(kPaper3d, 0.02);
  const std::vector<std::uint8_t> bytes = Encode(SurveyTasks(chain, curve, test::ModularParams())[1]);
  for (const size_t cut : {size_t(0), size_t(3), bytes.size() / 2, bytes.size() - 1}) {
    const std::vector<std::uint8_t> part(bytes.begin(), bytes.begin() + cut);
    EXPECT_THROW(DecodeTask(part), std::invalid_argument) << cut;
  }
  std::vector<std::uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_THROW(DecodeTask(longer), std::invalid_argument);
  EXPECT_THROW(DecodeSurvey(bytes), std::invalid_argument);  // a task is not a survey
}

TEST(Choose, TheCheapestPathIsExactForTheCandidatesGiven) {
  // random layered graphs against every path enumerated
  std::mt19937 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    const int full = 1 + trial % 4;
    Layers layers(full + 1);
    for (int j = 0; j <= full; ++j)
      for (int c = 0; c < 1 + static_cast<int>(rng() % 4); ++c) layers[j].push_back({j == full ? 100 : 10 * j, Pose()});
    std::vector<Survey> surveys(full);
    for (int j = 0; j < full; ++j)
      for (int a = 0; a < static_cast<int>(layers[j].size()); ++a)
        for (int b = 0; b < static_cast<int>(layers[j + 1].size()); ++b)
          if (rng() % 3) surveys[j].edges.push_back({a, b, std::uniform_real_distribution<double>(0, 1)(rng), {}, Pose()});
    // brute force over every path of candidate indices
    double best = INFINITY;
    std::vector<int> path(full + 1, 0);
    std::function<void(int, double)> walk = [&](int j, double cost) {
      if (j == full) {
        best = std::min(best, cost);
        return;
      }
      for (const Edge& e : surveys[j].edges)
        if (e.start == path[j]) {
          path[j + 1] = e.end;
          walk(j + 1, cost + e.cost);
        }
    };
    for (int a = 0; a < static_cast<int>(layers[0].size()); ++a) {
      path[0] = a;
      walk(0, 0);
    }
    const Choice c = ChooseJunctions(layers, surveys, false);
    ASSERT_EQ(c.complete, std::isfinite(best)) << trial;
    if (!c.complete) continue;
    EXPECT_NEAR(c.cost, best, 1e-12) << trial;
    // the path is one of reached pairs and costs what it says
    double sum = 0;
    for (int j = 0; j < full; ++j) {
      const Edge& e = surveys[j].edges[c.edge[j]];
      EXPECT_EQ(e.start, c.node[j]);
      EXPECT_EQ(e.end, c.node[j + 1]);
      sum += e.cost;
    }
    EXPECT_NEAR(sum, c.cost, 1e-12);
  }
}

TEST(Candidates, FramesSitOnTheCurveAlongItsTangentEquationOnesFirst) {
  const Chain chain = Snake24();
  const Backbone curve = BezierBackbone(kPaper3d, 0.02);
  Pose X;
  X.R = MinimalRotation(Eigen::Vector3d::UnitX(), curve.tangent(0));
  const Segmentation seg = Segment(chain, curve, X, test::ModularParams());
  const Layers layers = CandidateFrames(curve, seg, FirstCandidates(seg, 4, {2, 2, 2, 2}, 8, true, false));
  ASSERT_EQ(layers.size(), 4u);
  EXPECT_EQ(layers[0].size(), 20u);  // the base: rolls only, as many as a junction's candidates
  for (int j = 0; j <= 3; ++j) {
    // Eq. 1's frame first
    const EndFrame& first = layers[j][0];
    EXPECT_EQ(first.index, j == 0 ? 0 : seg.end_index[j - 1]);
    EXPECT_LT((first.frame.R - seg.frames[j].R).norm(), 1e-12);
    for (const EndFrame& e : layers[j]) {
      EXPECT_LT((e.frame.p - curve.point(e.index)).norm(), 1e-12);
      EXPECT_LT((e.frame.R.col(0) - curve.tangent(e.index)).norm(), 1e-9);
      EXPECT_LT((e.frame.R.transpose() * e.frame.R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
      if (j == 3) {
        EXPECT_LE(e.index, seg.end_index[2]);  // the tip only backs off
      }
    }
  }
}

TEST(Scheme, EveryControllersLoadIsCountedAndTheMainFitsNothing) {
  const Chain chain = Snake24();
  const Backbone curve = BezierBackbone(kPaper3d, 0.02);
  Pose X;
  X.R = MinimalRotation(Eigen::Vector3d::UnitX(), curve.tangent(0));
  SchemeParams p = test::ModularParams();
  Scheme scheme(chain, p);
  const SchemeResult r = scheme.Solve(curve, X);
  ASSERT_EQ(r.load.modules.size(), 3u);
  EXPECT_GT(r.load.main.cpu_seconds, 0);
  EXPECT_EQ(r.load.main.evaluations, 0);  // every fit and test is a module controller's
  for (const Load& l : r.load.modules) {
    EXPECT_GT(l.cpu_seconds, 0);
    EXPECT_GT(l.evaluations, 0);
  }
  EXPECT_GT(r.choice.tests, 0);
  // the single controller is one controller
  p.method = Method::kSingle;
  const SchemeResult s = Scheme(chain, p).Solve(curve, X);
  ASSERT_EQ(s.load.modules.size(), 1u);
  EXPECT_GT(s.load.modules[0].evaluations, 0);
}

TEST(Params, EachStageChecksItsOwnSettings) {
  SchemeParams p = test::ModularParams();
  EXPECT_NO_THROW(p.Check());
  auto fails = [](SchemeParams q, const std::string& key) {
    try {
      q.Check();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what()).rfind(key + ":", 0) == 0;
    }
    return false;
  };
  // one wrong value per stage, and the key its message names
  const std::vector<std::pair<std::function<void(SchemeParams*)>, std::string>> cases = {
      {[](SchemeParams* x) { x->fit.k = 9; }, "scheme.k"},
      {[](SchemeParams* x) { x->fit.commit = 3; }, "scheme.commit"},
      {[](SchemeParams* x) { x->fit.step = 0; }, "scheme.grid.step_deg"},
      {[](SchemeParams* x) { x->candidates.rolls = 0; }, "scheme.candidates.rolls"},
      {[](SchemeParams* x) { x->wln.tol_pos = NAN; }, "scheme.wln.tol"},
      {[](SchemeParams* x) { x->epsilon = -1; }, "scheme.epsilon"},
      {[](SchemeParams* x) { x->threads = -2; }, "scheme.threads"},
  };
  SchemeParams q = p;
  for (const auto& [change, key] : cases) {
    q = p;
    change(&q);
    EXPECT_TRUE(fails(q, key)) << key;
  }
  EXPECT_THROW(Scheme(Snake24(), q), std::invalid_argument);  // the constructor checks too
}

}  // namespace
}  // namespace hyperfit
