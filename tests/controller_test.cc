// hyperfit::Controller: a tick never waits for the planner unless told to, a late plan, the
// blend within the joint speed limit, and the base roll chosen for a follow-the-leader path.
#include "hyperfit/control/controller.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <thread>

#include "hyperfit/control/base_roll.h"
#include "hyperfit/io/scenario.h"
#include "test_util.h"

namespace hyperfit {
namespace {

using test::BoltedParams;
using test::Snake24;
using test::SwayingCurve;
using test::TangentBase;

// A planner solve that waits until the test opens its gate, then solves as Scheme::Solve does.
struct Gate {
  std::promise<void> open;
  std::shared_future<void> opened = open.get_future().share();
  std::atomic<int> started{0};
  PlanSolve Solve() {
    return [this](Scheme& s, const Backbone& curve, const Pose& X_WB, const std::vector<double>* previous) {
      ++started;
      opened.wait();
      return s.Solve(curve, X_WB, previous);
    };
  }
};

// the first 60 % of `c`: the last module loses its segment, so the previous junctions cannot
// be kept (a bounded tick holds its answer, misses, and asks the planner)
Backbone OtherCurve(const Backbone& c) { return c.Slice(0, c.IndexAtArc(0.6 * c.length())); }

// The 24-joint snake bolted at the paper's swaying 3-D curve, its first cold solve, and a curve
// the kept junctions cannot follow.
class ControllerTest : public ::testing::Test {
 protected:
  const Chain chain = Snake24();
  Scheme scheme{chain, BoltedParams(1)};
  const Backbone c0 = SwayingCurve(0);
  const Pose base = TangentBase(c0);
  const Backbone other = OtherCurve(c0);
  SchemeResult First() { return scheme.Solve(c0, base); }
};

double LargestStep(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

TEST_F(ControllerTest, APlanThatIsNotReadyNeverBlocksATick) {
  ControllerParams p;
  p.replan_ticks = 2;
  p.wait_for_plans = false;
  Gate gate;
  Controller controller(&scheme, p, First(), gate.Solve());
  // the gate stays shut: every tick returns (a blocked tick would hang the test), with the
  // warm solution's targets, the plan late from its due tick on, no cold solve on the tick
  for (int k = 0; k < 20; ++k) {
    const ControlStep& step = controller.Tick(other, base);
    EXPECT_FALSE(step.cold_on_tick) << "tick " << k;
    EXPECT_FALSE(step.plan_applied) << "tick " << k;
    if (k >= p.replan_ticks) {
      EXPECT_TRUE(step.plan_late) << "tick " << k;
    }
  }
  EXPECT_EQ(controller.asked(), 1);  // one request at a time
  // the planner thread took it (it may not have woken yet when the ticks ran)
  for (int k = 0; k < 10000 && gate.started.load() == 0; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(gate.started.load(), 1);
  // opened: the plan takes effect on a later tick, without the tick waiting for it
  gate.open.set_value();
  bool applied = false;
  for (int k = 0; k < 20000 && !applied; ++k) {
    applied = controller.Tick(other, base).plan_applied;
    if (!applied) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_TRUE(applied);
  EXPECT_TRUE(controller.solution().all_met);
}

TEST_F(ControllerTest, ALatePlanIsWaitedForWhenTheRunMustNotDependOnTheMachine) {
  ControllerParams p;
  p.replan_ticks = 3;
  p.wait_for_plans = true;
  Gate gate;
  Controller controller(&scheme, p, First(), gate.Solve());
  for (int k = 0; k < p.replan_ticks; ++k) EXPECT_FALSE(controller.Tick(other, base).plan_late);
  std::atomic<bool> released{false};
  std::thread opener([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    released = true;
    gate.open.set_value();
  });
  // the due tick waits for the plan, then applies it
  const ControlStep& due = controller.Tick(other, base);
  EXPECT_TRUE(released.load());
  EXPECT_TRUE(due.plan_late);
  EXPECT_TRUE(due.plan_applied);
  EXPECT_EQ(controller.plans(), 1);
  opener.join();
}

TEST_F(ControllerTest, TargetsReachANewSolutionWithinTheSpeedLimit) {
  ControllerParams p;
  p.speed_limit = 1.0;
  p.replan_ticks = 1;
  Controller controller(&scheme, p, First());
  std::vector<double> before = controller.step().q;
  int k = 0;
  for (; k < 3000; ++k) {
    const ControlStep& step = controller.Tick(other, base);
    const double dq = LargestStep(step.q, before);
    ASSERT_LE(dq, p.speed_limit * p.period * (1 + 1e-12)) << "tick " << k;
    ASSERT_LE(step.target_speed_max, p.speed_limit * (1 + 1e-12)) << "tick " << k;
    for (size_t i = 0; i < step.q.size(); ++i) ASSERT_NEAR(step.qdot[i], (step.q[i] - before[i]) / p.period, 1e-9);
    before = step.q;
    if (controller.plans() > 0 && LargestStep(step.q, controller.solution().q) < 1e-9) break;
  }
  EXPECT_GE(controller.plans(), 1);
  EXPECT_LT(k, 3000) << "the targets never reached the plan's solution";
  EXPECT_GT(k, 10) << "a far move took too few ticks for the speed limit";
}

TEST(Controller, TheBaseRollSuitsTheWholePath) {
  Scenario s = LoadScenario(test::Source("scenarios/follow_the_leader.yaml"));
  s.scheme.method = Method::kModular;  // junctions on the curve: a roll can miss them
  MjModelPtr model = LoadModel(s.model);
  const Chain chain = Chain::FromModel(model.get(), s.model);
  const Backbone curve = BuildCurve(s);
  const Pose base = BuildBase(s, curve, chain.model_base());
  const Motion motion = BuildMotion(s, curve, base, chain.length());
  const BaseRollChoice choice = ChooseBaseRoll(chain, s.scheme, motion, 12, 3);
  ASSERT_EQ(choice.scores.size(), 12u);
  const RollScore* chosen = nullptr;
  for (const RollScore& r : choice.scores)
    if (r.roll == choice.roll) chosen = &r;
  ASSERT_NE(chosen, nullptr);
  // the chosen roll meets every junction on every sampled curve, and no roll does better
  EXPECT_EQ(chosen->met, choice.samples);
  for (const RollScore& r : choice.scores) {
    EXPECT_LE(r.met, chosen->met);
    if (r.met == chosen->met) {
      EXPECT_GE(r.mean_rms, chosen->mean_rms);
    }
  }
  // the slide cannot roll: a roll that misses on part of the path exists (the choice matters)
  int worse = 0;
  for (const RollScore& r : choice.scores) worse += r.met < chosen->met;
  EXPECT_GT(worse, 0);
}

}  // namespace
}  // namespace hyperfit
