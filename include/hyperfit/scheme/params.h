// Settings of the modular control scheme, one struct per stage, each checked by its Check().
#pragma once

#include <cmath>
#include <string>

namespace hyperfit {

constexpr double kDeg = M_PI / 180.0;

/// The pipeline variants (paper section 2 and the baselines it is compared with).
enum class Method {
  kModular,  // fixed junctions: candidate junctions, survey, choice, bounded WLN, refinement, repair
  kPaper,    // the paper as written: Eq. 1's frames, fit, clamped WLN
  kSingle,   // one controller: a grid fit of the whole robot along the whole curve, no WLN
  kFitOnly,  // Eq. 1's segments, per-module fit, no WLN
  kWlnOnly,  // Eq. 1's frames, WLN from the straight pose, no fit
  kWholeBody,  // the whole-body shape solver: multiple shooting over the modules, the junction
               // frames shared variables (hyperfit/scheme/wholebody/solver.h); the default
};
const char* ToString(Method m);
/// Parses "modular", "paper", "single", "fit-only", "wln-only", "wholebody"; throws
/// std::invalid_argument.
Method ParseMethod(const std::string& s);

/// Bracketing and grid fit (Eqs. 2-3).
struct FitParams {
  int k = 2;                  // joints fitted at the same time
  int commit = 0;             // joints committed per window; 0 = k (non-overlapping windows)
  double q_min = -70 * kDeg;  // grid lower bound (rad), intersected with the joint limits
  double q_max = 70 * kDeg;   // grid upper bound (rad)
  double step = 5 * kDeg;     // grid increment (rad)
  bool prune = true;          // branch-and-bound on the partial cost (same argmin, less work)
  /// Throws std::invalid_argument naming the scenario key (scheme.k, scheme.grid...).
  void Check() const;
};

/// Weighted least-norm position control (Eqs. 4-8).
struct WlnParams {
  bool bounded = true;         // damped, limit-respecting active-set step; false: the paper's
                               // undamped step with clamping
  bool weighted = true;        // Eq. 7's weights; false: W = I (a plain pseudo-inverse)
  int max_iterations = 200;    // iteration budget
  double tol_pos = 1e-9;       // position tolerance (model units)
  double tol_rot = 1e-9;       // orientation tolerance (rad)
  int give_up_iteration = 0;   // bounded: give up (unreachable) at this iteration (0: never) if
  double give_up_error = 0.01; // the end error (position or rad) is still above this; a test
                               // (> 0) also skips the position-first pass after an unreachable pose
  void Check() const;
};

/// Null-space shape refinement and the extra starts of a module controller.
struct RefineParams {
  int iterations = 10;  // Gauss-Newton iterations on the shape cost (0: off)
  int starts = 3;       // extra random starts of a module that misses its end (each: WLN,
                        // refinement): a rescue of reachability, not a polish of the shape
  void Check() const;
};

/// The junction candidates the main controller offers the module controllers.
struct CandidateParams {
  int shifts = 1;  // positions on each side of Eq. 1's junction (2 shifts + 1 positions)
  int rolls = 8;   // rolls of each frame about the tangent, evenly over 360 degrees at a free
                   // junction (the rolls a free end roll may reach), over 180 at the base and
                   // with fixed rolls (a half turn of a module's base is the same module with
                   // every angle negated, for symmetric limits)
  bool survey = true;  // offer candidates at all (false: Eq. 1's junctions only, no survey)
  void Check() const;
};

/// Everything the scheme needs besides the robot and the curve.
struct SchemeParams {
  Method method = Method::kWholeBody;
  int module_joints = 8;  // joints per module
  double epsilon = 0.05;  // Eq. 1 threshold (model units)
  FitParams fit;
  WlnParams wln;
  RefineParams refine;
  CandidateParams candidates;
  bool base_roll = true;  // the base frame may roll about the tangent (the base pose follows)
  int threads = 1;        // module controllers run on this many threads (0: every core)
  /// Checks every stage's settings and the ones that join them (k within a module).
  void Check() const;
};

/// Which stages a method runs: the methods are configurations of one pipeline.
struct Pipeline {
  bool single = false;      // one controller fits the whole robot (the heavy baseline)
  bool candidates = false;  // offer shifted and rolled junctions (else Eq. 1's frames only)
  bool fit = true;          // grid fit (Eqs. 2-3)
  bool wln = true;          // meet the six end constraints (Eqs. 4-8)
  bool bounded = true;      // ... with the bounded step (else the paper's clamped one)
  bool refine = false;      // null-space refinement and extra starts
  bool repair = false;      // re-solve a module from the frame reached upstream
  bool free_roll = false;   // each module picks its own end roll (position and tangent at the
                            // junctions), solved in order from the frame reached before it
  bool wholebody = false;   // the module fits (and the single fit) start the whole-body shape
                            // iteration instead of the junction survey and WLN
};
Pipeline PipelineOf(Method method);

/// The modular scheme with Eq. 1's junctions only: one candidate per junction, the base unrolled.
void UseEquationOneJunctions(SchemeParams* params);

}  // namespace hyperfit
