// Where the module controllers run: an executor that sends every call through bytes to a fresh
// controller (what an MPI rank does, without MPI) gives the threads' results bit for bit, for
// cold solves and control ticks; every module call goes through it; a controller that does not
// answer keeps its module's previous target; a lost one stops the solve.
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>

#include "hyperfit/scheme/executor.h"
#include "hyperfit/scheme/scheme.h"
#include "test_util.h"

namespace hyperfit {
namespace {

using test::BoltedParams;
using test::SwayingCurve;
using test::Snake24;
using test::TangentBase;

// every call: the task to bytes and back, a controller of its own, the answer to bytes and back
class BytesExecutor : public ModuleExecutor {
 public:
  std::vector<ModuleReply> Run(ModuleCall call, const std::vector<const ModuleTask*>& tasks, int) override {
    std::vector<ModuleReply> replies;
    for (const ModuleTask* t : tasks) {
      calls[call == ModuleCall::kSurvey ? 0 : 1]++;
      if (lose) throw ModuleControllerLost("module rank gone");
      if (t->index == silent_module) {
        ModuleReply r;
        r.error = "missed its deadline";
        replies.push_back(r);
        continue;
      }
      ModuleController c;
      ModuleReply r = RunModuleCall(c, call, DecodeTask(Encode(*t)));
      if (r.ok && call == ModuleCall::kSurvey) r.survey = DecodeSurvey(Encode(r.survey));
      if (r.ok && call == ModuleCall::kSolve) r.solution = DecodeSolution(Encode(r.solution));
      replies.push_back(std::move(r));
    }
    return replies;
  }
  // the whole-body method's: the setup through bytes once, every call and answer through bytes
  void Shoot(const wholebody::ShootingSetup& setup, const std::vector<wholebody::ShootingCall>& calls,
             std::vector<wholebody::ShootingReply>* replies) override {
    if (!setup_ || setup_->id != setup.id)
      setup_ = std::make_unique<wholebody::ShootingSetup>(wholebody::DecodeSetup(wholebody::Encode(setup)));
    replies->clear();
    for (const wholebody::ShootingCall& c : calls) {
      ++shooting_calls;
      wholebody::ShootingWorker worker(*setup_, c.module);  // a fresh one every call
      replies->push_back(wholebody::DecodeReply(wholebody::Encode(worker.Answer(wholebody::DecodeCall(wholebody::Encode(c))))));
    }
  }
  std::unique_ptr<wholebody::ShootingSetup> setup_;
  long shooting_calls = 0;
  std::atomic<long> calls[2] = {{0}, {0}};
  int silent_module = -1;
  bool lose = false;
};

// the whole-body method: its setup, calls and answers through bytes, a fresh module controller
// per call, give the threads' q bit for bit, cold and on ticks; every module step goes through
TEST(Executor, WholeBodyCallsThroughBytesGiveTheThreadsResultsBitForBit) {
  const Chain chain = Snake24();
  SchemeParams sp = BoltedParams(2);
  sp.method = Method::kWholeBody;
  Scheme threads(chain, sp), remote(chain, sp);
  auto bytes = std::make_shared<BytesExecutor>();
  remote.UseExecutor(bytes);
  const Backbone c0 = SwayingCurve(0);
  const Pose base = TangentBase(c0);
  SchemeResult a = threads.Solve(c0, base), b = remote.Solve(c0, base);
  ASSERT_TRUE(a.all_met);
  EXPECT_EQ(a.q, b.q);
  EXPECT_EQ(bytes->calls[0] + bytes->calls[1], 0);  // no call of the modular kind
  const long cold = bytes->shooting_calls;
  EXPECT_GT(cold, 3 * 10);  // fits, rounds, backward steps: all of them module calls
  for (int t = 1; t <= 5; ++t) {
    a = threads.Track(SwayingCurve(t), base, a);
    b = remote.Track(SwayingCurve(t), base, b);
    ASSERT_EQ(a.q, b.q) << "tick " << t;
  }
  EXPECT_GE(bytes->shooting_calls - cold, 5 * 3 * 3);  // every tick's rounds too
  // the load is the module controllers': the main controller only coordinates
  double modules = 0;
  for (const Load& l : a.load.modules) modules += l.cpu_seconds;
  EXPECT_GT(modules, 0);
}

TEST(Executor, BytesToFreshControllersGiveTheThreadsResultsBitForBit) {
  const Chain chain = Snake24();
  Scheme threads(chain, BoltedParams(2)), remote(chain, BoltedParams(2));
  auto bytes = std::make_shared<BytesExecutor>();
  remote.UseExecutor(bytes);
  const Backbone c0 = SwayingCurve(0);
  const Pose base = TangentBase(c0);
  SchemeResult a = threads.Solve(c0, base), b = remote.Solve(c0, base);
  EXPECT_EQ(a.q, b.q);
  EXPECT_GT(bytes->calls[0], 0);  // the surveys went through it
  EXPECT_GT(bytes->calls[1], 0);  // and the solves
  const long before = bytes->calls[1];
  for (int t = 1; t <= 5; ++t) {
    a = threads.Track(SwayingCurve(t), base, a);
    b = remote.Track(SwayingCurve(t), base, b);
    ASSERT_EQ(a.q, b.q) << "tick " << t;
  }
  EXPECT_GE(bytes->calls[1] - before, 5 * 3);  // every tick's module solves too
}

TEST(Executor, AModuleWithoutAnAnswerKeepsItsPreviousTarget) {
  const Chain chain = Snake24();
  Scheme scheme(chain, BoltedParams(1));
  auto bytes = std::make_shared<BytesExecutor>();
  scheme.UseExecutor(bytes);
  const Backbone c0 = SwayingCurve(0);
  const Pose base = TangentBase(c0);
  const SchemeResult first = scheme.Solve(c0, base);
  bytes->silent_module = 1;
  const SchemeResult r = scheme.Track(SwayingCurve(1), base, first);
  ASSERT_EQ(r.q.size(), first.q.size());
  for (int i = 8; i < 16; ++i) EXPECT_EQ(r.q[i], first.q[i]) << "joint " << i;
  EXPECT_EQ(r.modules[1].solution.status, SolveStatus::kFailed);
  EXPECT_EQ(r.modules[1].solution.message, "missed its deadline");
}

TEST(Executor, ALostControllerStopsTheSolve) {
  const Chain chain = Snake24();
  SchemeParams sp = test::ModularParams();
  sp.threads = 2;
  Scheme scheme(chain, sp);
  auto bytes = std::make_shared<BytesExecutor>();
  scheme.UseExecutor(bytes);
  bytes->lose = true;
  const Backbone c0 = SwayingCurve(0);
  EXPECT_THROW(scheme.Solve(c0, TangentBase(c0)), ModuleControllerLost);
  scheme.UseExecutor(nullptr);  // back on the threads
  EXPECT_TRUE(scheme.Solve(c0, TangentBase(c0)).all_met);
}

// A long robot's ticks call the executor from several runs at once: through bytes they give the
// threads' results, and a controller lost in one run stops the tick with the error, not a crash.
TEST(Executor, TicksInRunsGoThroughItAndStopWhenAControllerIsLost) {
  const Chain chain = test::Snake96();
  Scheme threads(chain, BoltedParams(2)), remote(chain, BoltedParams(2));
  const Backbone c0 = test::BreathingHelix(0);
  const Pose base = TangentBase(c0);
  const SchemeResult first = threads.Solve(c0, base);
  ASSERT_TRUE(first.all_met);
  auto bytes = std::make_shared<BytesExecutor>();
  remote.UseExecutor(bytes);
  SchemeResult a = first, b = first;
  for (int t = 1; t <= 2; ++t) {
    a = threads.Track(test::BreathingHelix(t), base, a);
    b = remote.Track(test::BreathingHelix(t), base, b);
    ASSERT_TRUE(a.warm && !a.rechosen) << "tick " << t;
    ASSERT_EQ(a.q, b.q) << "tick " << t;
  }
  EXPECT_GE(bytes->calls[1], 2 * 12);
  bytes->lose = true;
  EXPECT_THROW(remote.Track(test::BreathingHelix(3), base, b), ModuleControllerLost);
  remote.UseExecutor(nullptr);  // back on the threads
  EXPECT_TRUE(remote.Track(test::BreathingHelix(3), base, b).all_met);
}

}  // namespace
}  // namespace hyperfit
