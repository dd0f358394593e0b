// The whole modular control scheme (paper section 2) and its comparison methods.
#pragma once

#include <cmath>
#include <memory>
#include <vector>

#include "scheme/junction_planner.h"
#include "scheme/main_controller.h"
#include "scheme/module_controller.h"
#include "scheme/thread_pool.h"
#include "scheme/types.h"

namespace hf {

/// How well a configuration follows the desired curve.
struct ShapeMetrics {
  double rms = 0, mean = 0, max = 0;  // distance of the link ends to the covered curve
  double frechet = 0;                 // discrete Fréchet distance, joint polyline vs curve
  int points = 0;                     // link ends measured
};

/// One module in the assembled robot.
struct ModuleReport {
  ModuleKind kind = ModuleKind::kFull;
  ModuleSolution solution;
  double junction_pos_error = 0;  // assembled module end vs desired frame j (world)
  double junction_rot_error = 0;  // rad
  double junction_curve_distance = 0;  // assembled module end to the curve
};

/// The outcome of one scheme solve.
struct SchemeResult {
  Method method = Method::kModular;
  std::vector<double> q;           // all joints, rad, chain order (= MJCF joint order)
  Pose base;                       // X_WB: world pose of the chain's root body
  Segmentation segmentation;
  JunctionPlan plan;               // feasibility-aware segmentation (modular method)
  std::vector<ModuleReport> modules;
  ShapeMetrics shape;
  double tip_error = 0;            // tip vs the end of the last segment
  double tip_angle_error = 0;      // last link's x axis vs the curve tangent there (rad)
  double segment_seconds = 0;      // main controller (segmentation and junction planning)
  double modules_seconds = 0;      // wall time of the module controllers (their parallel passes)
  double starts_seconds = 0;       // ... of which the whole-robot shape test and the extra starts
  double repair_seconds = 0;       // wall time of downstream repairs
  double seconds = 0;              // whole solve, wall
  double cpu_seconds = 0;          // sum over module controllers
  double max_module_seconds = 0;   // the largest module controller
  long fit_evaluations = 0;        // sum over module controllers
  long max_module_evaluations = 0;
  int repaired = 0;                // modules re-solved from the reached upstream frame
  int escalations = 0;             // repair passes with a raised orientation weight
  bool all_met = false;            // every controlled module met its end constraints
  double reference_rms = NAN;      // the single controller's shape RMS, when the extra starts
                                   // needed the whole-robot test (decision 22) ...
  bool reference_partial = false;  // ... over the link ends fitted when the test was decided (a
                                   // lower bound: the fit stopped early)
  int start_modules = 0;           // modules that ran extra starts
};

/// Result of repositioning the tip with the last module only (paper section 2.4).
struct TipMoveResult {
  std::vector<double> q;     // all joints (only the last module's changed)
  WlnResult wln;
  double tip_error = 0;      // reached tip vs the requested one
  double config_change = 0;  // |q_new - q_old| over all joints (rad)
  double max_body_motion = 0;  // largest displacement of a link end outside the last module
};

/// Runs the scheme; owns the thread pool and one module-controller workspace per thread.
class Scheme {
 public:
  Scheme(Chain chain, SchemeParams params);
  const Chain& chain() const { return chain_; }
  const SchemeParams& params() const { return params_; }

  /// Solves for `curve` (world) with the robot's root body at X_WB. `previous` (optional,
  /// all joints) is what a failed module controller falls back to.
  SchemeResult Solve(const Backbone& curve, const Pose& X_WB, const std::vector<double>* previous = nullptr,
                     int inject_fault_module = -1);

  /// Moves the tip to `tip_W` (and, if given, its approach axis to `approach_W`) by WLN on the
  /// last controlled module from the configuration `q` (all joints), the rest held.
  TipMoveResult MoveTip(const std::vector<double>& q, const Pose& X_WB, const Eigen::Vector3d& tip_W,
                        const Eigen::Vector3d* approach_W = nullptr);

 private:
  void Finish(const Backbone& curve, SchemeResult* r) const;
  // the single controller's grid fit of every joint along the curve from the root's frame
  // (curve frame of the first joint); throws std::invalid_argument above kMaxModuleJoints
  // (`observer`: told after each window; may stop the fit)
  std::vector<double> FitWhole(const Backbone& curve, const Pose& frame0, FitObserver* observer = nullptr);
  Chain chain_;
  SchemeParams params_;
  std::unique_ptr<ThreadPool> pool_;
  std::vector<ModuleController> controllers_;
  GridFitter whole_fitter_;  // FitWhole's (the single method's and the whole-robot shape test's)
  FitStats whole_fit_;
};

/// A measured reference for the shape with the junctions of a solve (issue 7's lower bound):
/// every controlled module restarted from `starts` random in-limit configurations (fixed
/// seed; WLN and null-space refinement, no fit), the best start that meets the module's end
/// constraints kept, and the modules assembled (their base frames are met, so they compose).
struct ShapeBound {
  int starts = 0;
  int modules = 0;                         // controlled modules
  int modules_met = 0;                     // ... with at least one start meeting the constraints
  std::vector<double> q;                   // assembled best-known configuration
  ShapeMetrics shape;                      // of q (best of the random starts and the method's own)
  ShapeMetrics random_shape;               // of the random starts alone (method's own where none met)
  std::vector<double> module_cost;         // best random-start shape cost per module (inf: none met)
  std::vector<double> method_cost;         // the method's own shape cost per module
};

/// Computes the ShapeBound of `r` (a solve of `curve` by `scheme`).
ShapeBound BoundShape(const Scheme& scheme, const Backbone& curve, const SchemeResult& r, int starts,
                      unsigned seed = 1);

/// Shape metrics of link ends [0, links) of the full chain against `curve` up to arc length
/// `covered` (world).
ShapeMetrics MeasureShape(const Chain& chain, const Pose& X_WB, const double* q, const Backbone& curve,
                          double covered, int links);

/// Discrete Fréchet distance between two polylines (Eiter & Mannila).
double DiscreteFrechet(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b);

}  // namespace hf
