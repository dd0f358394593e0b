// The modular control scheme (paper section 2) as one pipeline, and its comparison methods as
// configurations of it.
#pragma once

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
  explicit MainClock(Load* load) : load_(load) {}
  void Start() { t0_ = ThreadCpuSeconds(); }
  void Stop() { load_->cpu_seconds += ThreadCpuSeconds() - t0_; }

 private:
  Load* load_;
  double t0_ = 0;
};

/// Runs the scheme; owns the thread pool and one module-controller workspace per thread.
class Scheme {
 public:
  /// Throws std::invalid_argument if params.Check() does.
  Scheme(Chain chain, SchemeParams params);
  const Chain& chain() const { return chain_; }
  const SchemeParams& params() const { return params_; }

  /// Solves for `curve` (world) with the robot's root body at X_WB (the base may roll about
  /// the curve's tangent, SchemeParams::base_roll; the result's base says where it is).
  /// `previous` (optional, all joints) is what a failed module controller falls back to.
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
  SchemeResult Track(const Backbone& curve, const Pose& X_WB, const SchemeResult& previous);

  /// The shape metrics of `r` against `curve` (Solve's results have them; the discrete Fréchet
  /// distance grows with the square of the robot's length).
  void Measure(const Backbone& curve, SchemeResult* r, bool frechet = true) const;

  /// Moves the tip to `tip_W` (and, if given, its approach axis to `approach_W`) by WLN on the
  /// last module from the configuration `q` (all joints), the rest held.
  TipMoveResult MoveTip(const std::vector<double>& q, const Pose& X_WB, const Eigen::Vector3d& tip_W,
                        const Eigen::Vector3d* approach_W = nullptr);

  /// The module controllers' settings for this scheme's method.
  ModuleSettings Settings() const;

  /// Where the module controllers run from now on (null: on this scheme's threads, the
  /// default). The executor must outlive the scheme's calls.
  void UseExecutor(std::shared_ptr<ModuleExecutor> executor);

 private:
  using MainClockRef = MainClock*;
  // one path through one set of candidates: the layers, the tasks that carry them, the
  // surveys' answers and the choice
  struct Path {
    bool fixed = false;  // Eq. 1's junctions: six constraints at each, never a free end roll
    Layers layers;
    std::vector<ModuleTask> tasks;
    std::vector<Survey> surveys;
    Choice choice;
  };
  // the survey rounds: the chosen path of the first candidates that reach every module, of the
  // finer rounds around it, and Eq. 1's own junctions (none: no path reaches every module)
  std::vector<Path> SurveyPaths(const Backbone& curve, int inject_fault_module, SchemeResult* r, MainClockRef main);
  // whether the first survey reached every module's Eq. 1 end from its Eq. 1 start
  bool EquationOneReached(const Backbone& curve, const Segmentation& seg, const Path& p) const;
  // a grid fit a module controller reported: from this start, as far as curve point `far`
  struct KnownFit {
    EndFrame start;
    int far = -1;
    ModuleVector q;
  };
  // module j's task gets the known fits of its starts; a survey's fits are kept
  void GiveKnownFits(const Layers& layers, int j, const std::vector<KnownFit>& known, ModuleTask* task) const;
  void KeepFits(const Layers& layers, int j, const ModuleTask& task, const Survey& survey,
                std::vector<KnownFit>* known) const;
  int FitEnd(const Layers& layers, int j) const;  // the farthest end candidate of module j (-1: partial)
  // Eq. 1's junctions, one candidate each, no survey
  Path EquationOnePath(const Backbone& curve, const Segmentation& seg, int inject_fault_module) const;
  // every path's segments solved by the module controllers (in parallel); assembles the best
  // path (all modules met, least shape cost) into r; returns whether its modules all met their ends
  bool SolvePaths(const Backbone& curve, const std::vector<Path>& paths, const std::vector<double>* previous,
                  SchemeResult* r, MainClockRef main);
  // one warm tick's shared state (Track)
  struct Tick;
  // a warm tick's modules [first, last), base to tip from junction `first`'s frame, each from
  // the frame its predecessor reached; the last ends on junction `last`'s whole frame when
  // `fixed_end`. False when a module misses its end.
  bool TrackRun(Tick& tick, int first, int last, bool fixed_end, int worker, Load* main_load) const;
  // a module's next try replaces its answer, and adds to its load
  static void Keep(ModuleSolution* kept, ModuleSolution next);
  // the robot assembled from one solution per module along `r->junctions`: base, q, modules
  void Compose(const Backbone& curve, const ModuleSolution* sols, SchemeResult* r) const;
  // Solve, with or without the base's roll among the candidates
  SchemeResult SolveFrom(const Backbone& curve, const Pose& X_WB, const std::vector<double>* previous,
                         int inject_fault_module, bool base_roll);
  // the junctions' shifts and rolls from Eq. 1's, and how well the modules met them
  void ReportJunctions(const Backbone& curve, SchemeResult* r) const;
  // the module tasks of `layers`, one per module
  std::vector<ModuleTask> Tasks(const Backbone& curve, const Segmentation& seg, const Layers& layers,
                                int inject_fault_module) const;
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
  // re-solves each module whose base was not reached from the frame it actually reached
  void Repair(SchemeResult* r);
  // the single controller: one grid fit of every joint along the curve
  SchemeResult SolveSingle(const Backbone& curve, const Pose& X_WB);

  Chain chain_;
  SchemeParams params_;
  Pipeline pipeline_;
  bool free_roll_ = false;  // the solve being run lets each module pick its end roll
  bool base_roll_ = false;  // ... offers the base's roll about the tangent as a candidate
  std::unique_ptr<ThreadPool> pool_;
  std::shared_ptr<ModuleExecutor> executor_;
};

}  // namespace hyperfit
