// The modular control scheme (paper section 2) as one pipeline, and its comparison methods as
// configurations of it.
#pragma once

#include <chrono>
#include <memory>
#include <vector>

#include "hyperfit/scheme/assemble.h"
#include "hyperfit/scheme/choose.h"
#include "hyperfit/scheme/executor.h"
#include "hyperfit/scheme/module/controller.h"
#include "hyperfit/scheme/params.h"
#include "hyperfit/scheme/segment.h"
#include "hyperfit/scheme/task.h"
#include "hyperfit/scheme/thread_pool.h"

namespace hyperfit {

/// The junctions a solve took and how they were chosen.
struct JunctionReport {
  bool surveyed = false;          // the module controllers surveyed candidates (modular)
  bool complete = false;          // a path of reached pairs joined every controlled module
  bool escalated = false;         // the first candidates had no such path: more were offered
  std::vector<double> shifts;     // arc-length shift of each interior junction from Eq. 1's
  std::vector<double> rolls_deg;  // roll of each junction frame 0..full from Eq. 1's (deg)
  double tip_shift = 0;           // arc-length shift of the tip from Eq. 1's end (<= 0)
  int candidates = 0;             // candidate frames offered, all layers
  int tests = 0;                  // reachability tests the module controllers ran
  double cost = 0;                // tested shape cost of the chosen path
};

/// The work of every controller in one solve.
struct SchemeLoad {
  Load main;                  // the main controller: segmentation, candidates, choice, assembly
  std::vector<Load> modules;  // each module controller: surveys, solves, repairs
};

/// The outcome of one scheme solve.
struct SchemeResult {
  Method method = Method::kModular;
  std::vector<double> q;            // all joints, rad, chain order (= MJCF joint order)
  Pose base;                        // X_WB: world pose of the chain's root body
  Segmentation segmentation;        // Eq. 1's
  std::vector<EndFrame> junctions;  // the chosen frames 0..full (index: point of the curve)
  JunctionReport choice;
  JunctionReport planned;           // the last Solve's choice, which Track ticks drift back to
  std::vector<ModuleReport> modules;
  ShapeMetrics shape;
  double tip_error = 0;         // tip vs the last chosen junction's point
  double tip_angle_error = 0;   // last link's x axis vs the curve tangent there (rad)
  bool all_met = false;         // every controlled module met its end frame (1e-6)
  bool free_roll = false;       // the modules picked their own end rolls: the junctions are met
                                // in position and tangent, each module solved from the frame
                                // its predecessor reached
  int repaired = 0;             // modules re-solved from the frame reached upstream
  bool warm = false;            // a Track tick solved from the previous answers
  bool rechosen = false;        // a Track tick chose the junctions again (Solve)
  int tick = 0;                 // Track ticks since the junctions were chosen (0: a Solve)
  double reference_rms = 0;     // ModuleShapeRms of the last solve that chose the junctions
  SchemeLoad load;
  std::vector<ModuleTask> solve_tasks;  // each module's solve task on the chosen path
  double seconds = 0;           // the whole solve, wall (the metrics above not included)
  double segment_seconds = 0;   // wall: segmentation, candidates, tasks
  double survey_seconds = 0;    // wall: the surveys and the choice
  double solve_seconds = 0;     // wall: the module controllers' solves
  double repair_seconds = 0;    // wall: the repairs
};

/// The shape RMS the module controllers report of their own answers: their link ends to their
/// own segments (a control tick judges itself by it; the curve metrics are Scheme::Measure's).
double ModuleShapeRms(const SchemeResult& r);

/// Result of repositioning the tip with the last module only (paper section 2.4).
struct TipMoveResult {
  std::vector<double> q;        // all joints (only the last module's changed)
  WlnResult wln;
  double tip_error = 0;         // reached tip vs the requested one
  double config_change = 0;     // |q_new - q_old| over all joints (rad)
  double max_body_motion = 0;   // largest displacement of a link end outside the last module
};

/// The main controller's CPU time, accumulated over its own stages on the thread that runs them
/// (the pool's jobs that run on the calling thread are the module controllers', not the main's;
/// a control tick's runs build their modules' tasks, the main controller's work, on theirs).
class MainClock {
 public:
  /// The time goes to `load`.
  explicit MainClock(Load* load) : load_(load) {}
  /// A stage of the main controller starts on this thread ...
  void Start() { t0_ = ThreadCpuSeconds(); }
  /// ... and ends: its CPU time is added.
  void Stop() { load_->cpu_seconds += ThreadCpuSeconds() - t0_; }

 private:
  Load* load_;
  double t0_ = 0;
};

/// How one solve attempt runs: the choices Scheme::Solve makes between its attempts, passed
/// down its stages (not settings of the scheme).
struct SolveMode {
  bool free_roll = false;  // each module picks its own end roll (position and tangent at the
                           // junctions), solved in order from the frame reached before it
  bool base_roll = false;  // the base's roll about the tangent is among the candidates
};

struct TickState;  // a control tick's runs' shared state (src/scheme/path_solve.h)
namespace wholebody {
class WholeBodySolver;   // the whole-body shape solver (hyperfit/scheme/wholebody/solver.h)
struct WholeBodyResult;
}  // namespace wholebody

/// How much a control tick may do (Scheme::Track).
enum class TickWork {
  kWithFallbacks,  // a missed module solves cold, the junctions are chosen again when needed
  kBounded,        // warm solves only: a real-time tick, its fallbacks left to a planner
};

/// Runs the scheme; owns the thread pool and one module-controller workspace per thread.
class Scheme {
 public:
  /// Throws std::invalid_argument if params.Check() does.
  Scheme(Chain chain, SchemeParams params);
  ~Scheme();
  const Chain& chain() const { return chain_; }
  const SchemeParams& params() const { return params_; }

  /// Solves for `curve` (world) with the robot's root body at X_WB (the base may roll about
  /// the curve's tangent, SchemeParams::base_roll; the result's base says where it is).
  /// `previous` (optional, all joints) is what a failed module controller falls back to.
  /// Method::kWholeBody holds the base at X_WB and runs its module controllers on this
  /// scheme's threads (never on an executor): `previous` and the fault are not used.
  SchemeResult Solve(const Backbone& curve, const Pose& X_WB, const std::vector<double>* previous = nullptr,
                     int inject_fault_module = -1);

  /// One control tick on a curve that moved a little since `previous` (a result of Solve or
  /// Track for the same robot): the main controller segments the curve (Eq. 1) and keeps the
  /// previous junction choice, each junction at its previous shift from Eq. 1's point with its
  /// frame turned onto the new tangent by the minimal rotation (the roll kept). The module
  /// controllers solve from their previous answers (WLN to the junction's point and tangent, a
  /// short null-space refinement, no grid fit), base to tip in runs of consecutive modules, the
  /// runs side by side: within a run each module starts from the frame its predecessor reached
  /// and picks its own end roll; a run starts from the kept frame of its first junction, which
  /// the run before meets whole (six constraints). The runs' junctions alternate between ticks,
  /// so no junction keeps a fixed roll two ticks running. When a full module misses its end, or
  /// the segmentation changed, the junctions are chosen again by Solve with the base held at
  /// X_WB (`rechosen` says so). The result is what the next tick warm-starts from. A tick's
  /// result has no curve metrics (`shape`): Measure adds them, off the tick.
  /// Method::kWholeBody: a fixed number of whole-body rounds from previous.q, each step held
  /// near it by a proximal term (a cold Solve when previous.q is not this robot's).
  /// With TickWork::kBounded (a real-time tick) there is no cold solve and no choice again: a
  /// module that misses its end leaves it missed (all_met false) and the modules after it go on
  /// from where it ended; a changed segmentation gives `previous` as it was (warm false). The
  /// caller's planner chooses the junctions again (hyperfit::Controller).
  SchemeResult Track(const Backbone& curve, const Pose& X_WB, const SchemeResult& previous,
                     TickWork work = TickWork::kWithFallbacks);

  /// The shape metrics of `r` against `curve` (Solve's results have them; the discrete Fréchet
  /// distance grows with the square of the robot's length).
  void Measure(const Backbone& curve, SchemeResult* r, bool frechet = true) const;

  /// Moves the tip to `tip_W` (and, if given, its approach axis to `approach_W`) by WLN on the
  /// last module from the configuration `q` (all joints), the rest held.
  TipMoveResult MoveTip(const std::vector<double>& q, const Pose& X_WB, const Eigen::Vector3d& tip_W,
                        const Eigen::Vector3d* approach_W = nullptr);

  /// The module controllers' settings for this scheme's method in a solve attempt's `mode`
  /// (the default: the candidates' rolls fixed).
  ModuleSettings Settings(SolveMode mode = {}) const;

  /// Where the module controllers run from now on (null: on this scheme's threads, the
  /// default). The executor must outlive the scheme's calls.
  void UseExecutor(std::shared_ptr<ModuleExecutor> executor);

 private:
  // --- the one-off solve (src/scheme/solve.cc) ---
  // Solve, with or without the base's roll among the candidates
  SchemeResult SolveFrom(const Backbone& curve, const Pose& X_WB, const std::vector<double>* previous,
                         int inject_fault_module, bool base_roll);
  // the attempts on the segmented result: free end rolls (when the method lets the modules
  // pick them), then fixed; the first whose modules all meet their ends, else the first
  SchemeResult Attempts(const Backbone& curve, const SchemeResult& segmented, bool base_roll,
                        const std::vector<double>* previous, int inject_fault_module, MainClock* main);
  // one attempt in `mode` on the segmented `r`: the survey rounds, then every chosen path
  // solved and the best assembled into r; returns whether its modules all met their ends
  bool Attempt(const Backbone& curve, SolveMode mode, const std::vector<double>* previous, int inject_fault_module,
               SchemeResult* r, MainClock* main);
  // every path's segments solved by the module controllers (in parallel); assembles the best
  // path (all modules met, least shape cost) into r; returns whether its modules all met their ends
  bool SolvePaths(const Backbone& curve, const std::vector<SurveyedPath>& paths, SolveMode mode,
                  const std::vector<double>* previous, SchemeResult* r, MainClock* main);
  // free end rolls: each path's modules base to tip, each from the frame its predecessor
  // reached (the paths side by side); `solve`: every path's narrowed tasks, path by path
  std::vector<ModuleSolution> SolveEachPath(const std::vector<SurveyedPath>& paths, const std::vector<ModuleTask>& solve,
                                            const Segmentation& seg, const std::vector<double>* previous);
  // re-solves each module whose base was not reached from the frame it actually reached
  void Repair(SchemeResult* r);

  // --- the survey rounds (src/scheme/survey.cc) ---
  // the rounds' shared state: the solve's inputs and the fits the controllers reported so far
  struct Rounds;
  // the chosen path of the first candidates that reach every module, of the finer rounds
  // around it, and Eq. 1's own junctions (none: no path reaches every module)
  std::vector<SurveyedPath> SurveyPaths(const Backbone& curve, SolveMode mode, int inject_fault_module, SchemeResult* r,
                                        MainClock* main);
  // one round: a survey of the candidates of `spec` and the choice; modules whose layers are
  // `reuse`'s keep its answers
  SurveyedPath SurveyRound(Rounds& rounds, const std::vector<LayerSpec>& spec, const SurveyedPath* reuse);
  // the finer rounds around `p`'s path: the rolls, then the positions, each at half the step
  // of the round before; the best path found
  SurveyedPath FinerRounds(Rounds& rounds, SurveyedPath p, int rolls);
  // Eq. 1's junctions, one candidate each, no survey
  SurveyedPath EquationOnePath(const Backbone& curve, const Segmentation& seg, int inject_fault_module) const;

  // --- the control tick (src/scheme/track.cc) ---
  // the runs side by side; when one misses, the tick again as one run; false when that misses
  bool SolveRuns(TickState& tick, const std::vector<int>& firsts, Load* main_load);
  // a warm tick's modules [first, last), base to tip from junction `first`'s frame, each from
  // the frame its predecessor reached; the last ends on junction `last`'s whole frame when
  // `fixed_end`. False when a module misses its end.
  bool TrackRun(TickState& tick, int first, int last, bool fixed_end, int worker, Load* main_load) const;
  // `previous` held as it was (a bounded tick that cannot keep its junctions)
  static SchemeResult Held(const SchemeResult& previous, const Load& main_load, std::chrono::steady_clock::time_point t0);
  // the junctions chosen again by Solve, the base held (the tick's work so far counts)
  SchemeResult ChooseAgain(const Backbone& curve, const Pose& X_WB, const SchemeResult& previous, const Load& main_load,
                           std::chrono::steady_clock::time_point t0);

  // --- the single controller (src/scheme/single.cc) ---
  // one grid fit of every joint along the curve
  SchemeResult SolveSingle(const Backbone& curve, const Pose& X_WB);

  // --- the whole-body shape solver (src/scheme/wholebody_solve.cc) ---
  // the solver's best of its starts, reported as a scheme result (module inject_fault_module's
  // controller throws: testing)
  SchemeResult SolveWholeBody(const Backbone& curve, const Pose& X_WB, const std::vector<double>* previous = nullptr,
                              int inject_fault_module = -1);
  // a control tick: a few proximal whole-body rounds from previous.q
  SchemeResult TrackWholeBody(const Backbone& curve, const Pose& X_WB, const SchemeResult& previous);
  // the result of a whole-body answer: modules, reached junctions, loads; `main` is the main
  // controller's work outside the solver (the segmentation)
  SchemeResult FromWholeBody(const Backbone& curve, const wholebody::WholeBodyResult& wb, const Segmentation& seg,
                             const Load& main) const;
  // a whole-body solve whose module call failed: every moving module keeps its previous target
  // (the rounds need them all), the failed one says why
  SchemeResult HeldWholeBody(const Backbone& curve, const Pose& X_WB, const std::vector<double>* previous,
                             const wholebody::ShootingCallFailed& e);

  // --- the module controllers' calls and the reports (src/scheme/scheme.cc) ---
  // the module tasks of `layers`, one per module, in `mode`
  std::vector<ModuleTask> Tasks(const Backbone& curve, const Segmentation& seg, const Layers& layers,
                                int inject_fault_module, SolveMode mode) const;
  // the module controllers' surveys, in parallel (a failed one reaches nothing), but for the
  // modules `skip` marks
  std::vector<Survey> SurveyAll(const std::vector<ModuleTask>& tasks, SchemeResult* r, const std::vector<char>& skip);
  // one module controller's solve (a failed one keeps `previous`)
  // (worker: the pool thread calling, -1: the scheme's own thread)
  ModuleSolution SolveOne(int worker, const ModuleTask& task, const std::vector<double>* previous) const;
  // the answer of a controller that gave none: the module's `previous` target, and why
  ModuleSolution Failed(const ModuleTask& task, const std::string& why, const std::vector<double>* previous) const;
  // the module controllers' solves, in parallel (a failed one keeps `previous`)
  std::vector<ModuleSolution> SolveAll(const std::vector<ModuleTask>& tasks, const std::vector<double>* previous);
  // the junctions' shifts and rolls from Eq. 1's, and how well the modules met them
  void ReportJunctions(const Backbone& curve, SchemeResult* r) const;

  Chain chain_;
  SchemeParams params_;
  Pipeline pipeline_;
  std::unique_ptr<ThreadPool> pool_;
  std::shared_ptr<ModuleExecutor> executor_;
  std::unique_ptr<wholebody::WholeBodySolver> wholebody_;  // Method::kWholeBody's, on pool_
};

}  // namespace hyperfit
