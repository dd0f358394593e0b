// The control tick: the previous junctions kept on the moved curve, the modules solved warm in
// runs side by side, the junctions chosen again when that fails or the shape strays.
#include "track.h"

#include <algorithm>
#include <chrono>

#include "compose.h"
#include "path_solve.h"
#include "wall_clock.h"

namespace hyperfit {
namespace {

// A control tick's null-space refinement iterations: the previous answer is already near the
// moved curve's best shape, and a tick must fit in a control period.
constexpr int kTrackRefineIterations = 1;
// A tick whose shape RMS grows past this factor of the last chosen junctions' chooses them
// again: each module picks its end roll for its own shape, and as the curve moves the rolls
// drift from what the next module needs.
constexpr double kRechooseAbove = 1.5;
// A control tick solves its modules in runs of this many, side by side (a robot of up to 48
// joints in one run): each run's first junction keeps its frame from the previous tick, so the
// run before must meet its roll too, and more runs mean more such junctions.
constexpr int kTrackRunModules = 6;

// each module controller's settings in a tick: from its previous answer, no extra starts
ModuleSettings TickSettings(ModuleSettings settings) {
  settings.refine.starts = 0;
  settings.refine.iterations = std::min(settings.refine.iterations, kTrackRefineIterations);
  return settings;
}

}  // namespace

bool KeepsJunctions(const Segmentation& seg, const SchemeResult& previous, int joints) {
  const Segmentation& before = previous.segmentation;
  return seg.kinds == before.kinds && seg.full == before.full &&
         static_cast<int>(previous.junctions.size()) == seg.full + 1 &&
         static_cast<int>(previous.q.size()) == joints && previous.modules.size() == seg.kinds.size();
}

namespace {

// junction j's point at its shift of `choice` from Eq. 1's, after point `lo`
int ShiftedIndex(const Backbone& curve, const Segmentation& seg, const JunctionReport& choice, int j, int lo) {
  const std::vector<double>& shifts = choice.shifts;
  const double shift = j < seg.full ? (j - 1 < static_cast<int>(shifts.size()) ? shifts[j - 1] : 0.0)
                                    : choice.tip_shift;
  return std::clamp(curve.IndexAtArc(curve.arc(seg.end_index[j - 1]) + shift + 1e-12), lo, curve.size() - 1);
}

}  // namespace

std::vector<EndFrame> KeptJunctions(const Backbone& curve, const Segmentation& seg, const SchemeResult& previous,
                                    const Pose& base_frame) {
  std::vector<EndFrame> junctions{{0, base_frame}};
  for (int j = 1; j <= seg.full; ++j) {
    const int at = ShiftedIndex(curve, seg, previous.choice, j, junctions.back().index + 1);
    junctions.push_back({at, NextFrame(curve, previous.junctions[j].frame, at)});
  }
  return junctions;
}

std::vector<int> PlannedJunctions(const Backbone& curve, const Segmentation& seg, const SchemeResult& previous) {
  std::vector<int> planned{0};
  for (int j = 1; j <= seg.full; ++j) planned.push_back(ShiftedIndex(curve, seg, previous.planned, j, planned.back() + 1));
  return planned;
}

std::vector<int> TickRuns(const Segmentation& seg, int tick) {
  const int count = (seg.full + kTrackRunModules - 1) / kTrackRunModules;
  std::vector<int> firsts{0};
  for (int i = 1; i < count; ++i) {
    const int b = i * seg.full / count + tick % 2;
    if (b > firsts.back() && b < seg.full) firsts.push_back(b);
  }
  firsts.push_back(static_cast<int>(seg.kinds.size()));
  return firsts;
}

SchemeResult KeepBetter(SchemeResult tick, SchemeResult again, double rms) {
  if (again.all_met && ModuleShapeRms(again) < rms) return again;
  tick.load.main += again.load.main;  // tried: its work counts
  for (size_t j = 0; j < tick.load.modules.size() && j < again.load.modules.size(); ++j)
    tick.load.modules[j] += again.load.modules[j];
  return tick;
}

SchemeResult Scheme::Track(const Backbone& curve, const Pose& X_WB, const SchemeResult& previous, TickWork work) {
  if (pipeline_.wholebody) return TrackWholeBody(curve, X_WB, previous);
  const auto t0 = std::chrono::steady_clock::now();
  SchemeResult r;
  r.method = params_.method;
  Load main_load;
  MainClock main(&main_load);

  // 1. the main controller segments the curve (Eq. 1); other modules: the junctions anew
  main.Start();
  r.segmentation = Segment(chain_, curve, X_WB, params_);
  main.Stop();
  const bool bounded = work == TickWork::kBounded;
  if (pipeline_.single || !KeepsJunctions(r.segmentation, previous, chain_.joints()))
    return bounded ? Held(previous, main_load, t0) : ChooseAgain(curve, X_WB, previous, main_load, t0);

  // 2. the previous junction choice on this curve, the runs, and the module controllers'
  // settings: from their previous answers, their own end rolls
  main.Start();
  r.segment_seconds = Since(t0);
  r.warm = true;
  r.tick = previous.tick + 1;
  r.junctions = KeptJunctions(curve, r.segmentation, previous, X_WB * chain_.root_offset());
  r.load.modules.assign(r.segmentation.kinds.size(), Load());
  const std::vector<int> firsts = TickRuns(r.segmentation, r.tick);
  TickState tick(chain_, params_.module_joints, curve, r.segmentation, previous,
                 TickSettings(Settings(SolveMode{true, false})), params_.refine, work, &r.junctions);
  tick.planned = PlannedJunctions(curve, r.segmentation, previous);
  r.planned = previous.planned;
  main.Stop();

  // 3. the module controllers solve the runs; when they miss, the junctions are chosen again
  // (a bounded tick's runs go on past a miss)
  const auto ts = std::chrono::steady_clock::now();
  if (!SolveRuns(tick, firsts, &main_load)) return ChooseAgain(curve, X_WB, previous, main_load, t0);
  r.solve_seconds = Since(ts);

  // 4. the robot assembled from the answers, the tip frame with the roll the last module took
  main.Start();
  r.free_roll = true;
  AssembleAnswers(chain_, params_.module_joints, curve, tick.sols, 0, r.segmentation.full, &r);
  r.solve_tasks = std::move(tick.tasks);
  main.Stop();
  r.seconds = Since(t0);
  r.load.main = main_load;
  ReportJunctions(curve, &r);

  // 5. a shape strayed from the last choice's: the junctions chosen again, the better kept
  const double rms = ModuleShapeRms(r);
  r.reference_rms = previous.reference_rms > 0 ? previous.reference_rms : rms;
  if (bounded || !(rms > kRechooseAbove * r.reference_rms)) return r;
  return KeepBetter(std::move(r), ChooseAgain(curve, X_WB, previous, main_load, t0), rms);
}

bool Scheme::SolveRuns(TickState& tick, const std::vector<int>& firsts, Load* main_load) {
  const int runs = static_cast<int>(firsts.size()) - 1;
  const std::vector<EndFrame> kept = tick.junctions;
  std::vector<Load> run_main(runs);
  std::vector<char> done(runs, 0);
  pool_->Run(runs, [&](int worker, int i) {  // one run: on this thread; a lost controller is rethrown
    done[i] = TrackRun(tick, firsts[i], firsts[i + 1], i + 1 < runs, worker, &run_main[i]);
  });
  for (const Load& l : run_main) *main_load += l;
  if (std::count(done.begin(), done.end(), 0) == 0) return true;
  if (runs == 1) return false;
  tick.junctions = kept;  // the tick again as one run, from the kept junctions
  return TrackRun(tick, 0, static_cast<int>(tick.sols.size()), false, -1, main_load);
}

bool Scheme::TrackRun(TickState& t, int first, int last, bool fixed_end, int worker, Load* main_load) const {
  KeptRun plan(t, first, last, fixed_end, main_load);
  PathSolve path(chain_, params_.module_joints, t.seg, first, t.junctions[first].frame,
                 [&](const ModuleTask& task) { return SolveOne(worker, task, &t.previous.q); }, &t.q, t.sols.data());
  return path.Run(last, plan);
}

SchemeResult Scheme::Held(const SchemeResult& previous, const Load& main_load,
                          std::chrono::steady_clock::time_point t0) {
  SchemeResult held = previous;
  held.warm = held.rechosen = held.all_met = false;
  held.load = SchemeLoad();
  held.load.main = main_load;
  held.seconds = Since(t0);
  return held;
}

SchemeResult Scheme::ChooseAgain(const Backbone& curve, const Pose& X_WB, const SchemeResult& previous,
                                 const Load& main_load, std::chrono::steady_clock::time_point t0) {
  SchemeResult again = SolveFrom(curve, X_WB, &previous.q, -1, false);
  again.rechosen = true;
  again.load.main += main_load;
  again.seconds = Since(t0);
  return again;
}

}  // namespace hyperfit
