// Parameters, tasks and results of the modular control scheme (plain values).
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "curve/backbone.h"
#include "model/chain.h"
#include "model/pose.h"

namespace hf {

constexpr double kDeg = M_PI / 180.0;

/// Why a solver stopped (cf. Drake's DifferentialInverseKinematicsStatus). Never NaN.
enum class SolveStatus {
  kConverged,      // every constraint within tolerance
  kMaxIterations,  // iteration budget spent before tolerance
  kUnreachable,    // stalled at the best reachable residual within the joint limits
  kSingular,       // Jacobian lost rank; a damped step was used
  kNotRun,         // the stage was not part of the method
  kFailed,         // the module controller threw (see message); previous target kept
};
const char* ToString(SolveStatus s);

/// The pipeline variants, all in one code path.
enum class Method {
  kModular,  // fit + bounded WLN + null-space shape refinement + downstream repair (default)
  kPaper,    // the paper as written: fit + clamped WLN, modules in the desired frames
  kSingle,   // one grid fit over the whole robot along the whole curve, no WLN
  kFitOnly,  // segmentation + per-module fit, no WLN
  kWlnOnly,  // segmentation + WLN from the straight pose, no fit
};
const char* ToString(Method m);
/// Parses "modular", "paper", "single", "fit-only", "wln-only"; throws std::invalid_argument.
Method ParseMethod(const std::string& s);

/// Bracketing and grid fit (Eqs. 2-3).
struct FitParams {
  int k = 2;                   // joints fitted at the same time
  int commit = 0;              // joints committed per window; 0 = k (non-overlapping windows)
  double q_min = -70 * kDeg;   // grid lower bound (rad), intersected with the joint limits
  double q_max = 70 * kDeg;    // grid upper bound (rad)
  double step = 5 * kDeg;      // grid increment (rad)
  double bracket_scale = 1.0;  // bracket arc length as a multiple of l_k (Eq. 2: 1)
  bool prune = true;           // branch-and-bound on the partial cost (same argmin, less work)
  double end_weight = 0.0;     // constraint-aware fit (beyond the paper): the module's last window
                               // also scores its end's squared distance to the end frame's origin
                               // and (last link's length x) its x axis's to the frame's x axis,
                               // times this (0: Eq. 3 as written)
};

/// Weighted least-norm position control (Eqs. 4-8).
struct WlnParams {
  bool bounded = true;          // damped, limit-respecting active-set step; false: the paper's
                                // undamped step with clamping
  bool h_as_written = true;     // Eq. 8 as written, dH/dq_i = (q_i - q_fit)^2; false: the
                                // gradient of H = 1/2 sum (q_i - q_fit)^2, i.e. q_i - q_fit
  bool weighted = true;         // Eq. 7's weights; false: W = I (a plain pseudo-inverse)
  bool chan_dubey = false;      // H = Chan & Dubey's joint-limit criterion, sum (q_max - q_min)^2 /
                                // (4 (q_max - q)(q - q_min)), instead of Eq. 8's distance to the fit
  int max_iterations = 200;     // iteration budget
  double tol_pos = 1e-9;        // position tolerance (model units)
  double tol_rot = 1e-9;        // orientation tolerance (rad)
  double lambda0 = 1e-3;        // initial Levenberg-Marquardt damping (bounded only)
  int give_up_iteration = 0;    // bounded: give up (unreachable) at this iteration (0: never) if
  double give_up_error = 0.01;  // the end error (position or rad) is still above this
  double priority_weight = 1e-3;  // orientation weight of the position-first fallback
                                  // when all six constraints are unreachable (0: none)
};

/// Gauss-Newton refinement of the shape cost in the null space of the end constraints.
struct RefineParams {
  int iterations = 10;      // outer iterations (0: off)
  double damping = 1e-4;    // Levenberg damping of the shape Hessian
  int search_window = 60;   // nearest-point search +- this many curve points (0: whole segment)
  int starts = 3;           // extra random starts per module (each: WLN, then refinement)
  int start_iterations = 2;   // refinement iterations per extra start (the best gets the rest)
  double starts_above = 1.2;  // ... run only when the shape cost exceeds this x the fit's (0: always)
  double finish_min_gain = 0.003;  // the winning start's remaining refinement stops at an
                                  // iteration gaining less than this fraction of its shape cost
  double starts_within = 1.08;  // ... and the whole robot's shape RMS (after every module's first
                                // pass) exceeds this x the single controller's (a grid fit of the
                                // whole robot, computed only then; 0: no whole-robot test, the
                                // starts run inside each module controller; docs/scheme.md 22)
  bool seed_start = false;  // also refine from the junction planner's configuration (q_seed)
                            // and keep the better shape (off: it won 6 of 136 modules that ran
                            // starts and costs a start; docs/scheme.md decision 19)
  double orientation_weight = 1.0;  // unreachable end frame: weight of its orientation error, in
                                    // lengths of the module's last link
};

/// Feasibility-aware segmentation (beyond the paper): where the junctions sit and how their
/// frames are rolled about the curve tangent, decided by the main controller before any module
/// runs so that every module's end frame is reachable.
struct JunctionParams {
  bool feasible = true;      // plan the junctions; false: Eq. 1's frames exactly as the paper
  bool guided = false;       // first try the junctions and rolls of a coarse greedy fit of the
                             // whole robot (one test per module); the beam search only if one fails
                             // (it also picks the beam's first base roll). Off: on random curves the
                             // beam alone is faster and as good; on, it is better on planar_wave and
                             // snake48_helix, which turn it on (docs/scheme.md 16, 20)
  double guided_accept = 1.5;  // ... accepted outright when its tested shapes cost at most this x
                               // the coarse fits' (else the beam search runs and the better wins)
  bool compare_shared = false;  // free roll: the beam search also tries the shared-roll frames
                                // (off: better on the 3-D paper curve, worse on random ones, and slower)
  bool free_roll = true;     // a junction frame's roll about the tangent is the one its module
                             // reaches in the test (position and tangent only); false: every
                             // frame is Eq. 1's minimal rotation turned by one shared roll offset
  int rolls = 2;             // roll offsets of the frames tried, evenly over [0, 180) degrees
                             // (2: 0 and 90, yaw or pitch joints bending in the curve plane)
  int max_rolls = 8;         // no plan reaches every module: also try the rest of this many
  bool base_roll = true;     // the base frame's roll is free (the robot's base pose follows it)
  double shift_max = 0.32;   // an interior junction moves along the curve by at most this
  double shift_step = 0.04;  // ... in steps of this (model units, rounded to curve points)
  bool tip_slack = true;     // the tip may end short of Eq. 1's end by Eq. 1's own slack
                             // (epsilon per module), when no plan reaches that end
  int beam = 2;              // junction candidates kept per junction (beam search; the searches
                             // of a tier share them, then, if no plan reaches, a beam each)
  int reached_per_base = 3;  // stop testing a base's end candidates (nearest Eq. 1's first)
                             // after this many reached (0: test all)
  int test_k = 0;            // grid fit k of the planner's coarse fits (0: the scheme's k and
                             // commit; with seed_modules they are the planned modules' fits)
  int test_iterations = 12;  // WLN iterations of the reachability test
  int give_up_iteration = 5;     // ... which gives up at this iteration (0 or >= test_iterations:
  double give_up_error = 0.003;  // never) if its end error is still above this (position or rad;
                                 // decision 23)
  double shape_spacing = 0.04;  // the planner's coarse fits and shape costs use the curve thinned
                                // to points about this far apart (whole points of the curve; 0:
                                // every point); junctions and their frames stay on the full curve
  double test_tol = 1e-6;    // a test reaches its end frame within this (position and rad)
  bool seed_modules = true;  // the modules start from the planned tests: q_seed and q_fit_seed (off,
                             // or with grid.end_weight > 0: each module runs its own grid fit;
                             // docs/scheme.md decision 23)
};

/// Everything the scheme needs besides the robot and the curve.
struct SchemeParams {
  Method method = Method::kModular;
  int module_joints = 8;    // joints per module
  double epsilon = 0.05;    // Eq. 1 threshold
  FitParams fit;
  WlnParams wln;
  RefineParams refine;
  JunctionParams junctions;
  bool repair = true;       // re-solve a module from the frame actually reached upstream
  int threads = 1;          // module controllers run on this many threads (0: hardware)
};

/// What a module controller is asked to do.
enum class ModuleKind {
  kFull,          // a full segment: fit, then meet the six end constraints
  kPartial,       // the curve ends inside the module: fit what is covered, no end constraint
  kUncontrolled,  // beyond the curve: hold the straight pose (q = 0)
};
const char* ToString(ModuleKind k);

/// One module's task, expressed in the module's base frame (frame j-1): a plain value.
struct ModuleTask {
  int index = 0;              // module number, 0-based
  int first_joint = 0;        // index of the module's first joint in the full chain
  ModuleKind kind = ModuleKind::kFull;
  Chain chain;                // the module's joints as a chain based at frame j-1
  Backbone segment;           // the segment in frame j-1 (empty if uncontrolled)
  Pose target;                // desired end frame in frame j-1 (T_{j-1}^j)
  bool fit = true;            // run the grid fit (else start from q_start)
  bool wln = true;            // run weighted least norm
  bool refine = true;         // run the null-space shape refinement
  FitParams fit_params;
  WlnParams wln_params;
  RefineParams refine_params;
  ModuleVector q_start;       // start when fit is off (default: zeros)
  ModuleVector q_seed;        // optional: a configuration known to reach the target (from the
                              // junction planner); WLN starts from it with q_fit_seed, else
                              // restarts from it if the fit's start fails
  ModuleVector q_fit_seed;    // optional, with q_seed: the junction planner's coarse fit from this
                              // base; the module takes it as its fit (no grid fit of its own) and
                              // starts WLN from q_seed (docs/scheme.md decision 23)
  bool inject_fault = false;  // testing: the controller throws (fault handling)
  bool defer_starts = false;  // leave the extra starts to the caller (ModuleController::ExtraStarts)
};

/// One module's answer.
struct ModuleSolution {
  int index = 0;
  ModuleVector q_fit;                       // after the grid fit (rad)
  ModuleVector q;                           // final (rad)
  SolveStatus status = SolveStatus::kNotRun;  // of the end constraints
  SolveStatus wln_status = SolveStatus::kNotRun;
  double fit_cost = 0;                      // sum of squared distances (Eq. 3), all windows; a
                                            // planned module (q_fit_seed): the shape cost of
                                            // the planner's fit on its segment
  long fit_evaluations = 0;                 // link-end positions evaluated by the grid fit
  int wln_iterations = 0;
  int refine_iterations = 0;
  double shape_cost_fit = 0, shape_cost = 0;  // sum of squared distances of link ends to the segment
  double pos_error = 0;                     // |end - target| (model units)
  double rot_error = 0;                     // angle between end and target frames (rad)
  double fit_seconds = 0, wln_seconds = 0, refine_seconds = 0, seconds = 0;
  bool repaired = false;                    // re-solved from the upstream frame actually reached
  std::string message;                      // why, when not converged
};

}  // namespace hf
