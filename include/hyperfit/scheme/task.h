// The values the main controller and the module controllers exchange: a module's task, and the
// answers to it. Plain values, to and from bytes: a module controller needs nothing else.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/model/pose.h"
#include "hyperfit/scheme/params.h"

namespace hyperfit {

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

/// What a module controller is asked to do with its segment.
enum class ModuleKind {
  kFull,          // a full segment: fit, then meet the six end constraints
  kPartial,       // the curve ends inside the module: fit what is covered, no end constraint
  kUncontrolled,  // beyond the curve: hold the straight pose (q = 0)
};
const char* ToString(ModuleKind k);

/// A candidate frame at one end of a module: a point of its stretch and a frame there.
struct EndFrame {
  int index = 0;  // point of the task's stretch
  Pose frame;     // world; its x axis along the curve tangent
};

/// The stages and settings a module controller runs with.
struct ModuleSettings {
  FitParams fit;
  WlnParams wln;
  RefineParams refine;
  bool fit_stage = true;     // grid fit (else start from the straight pose)
  bool wln_stage = true;     // meet the end constraints
  bool refine_stage = true;  // null-space refinement and extra starts
  bool free_end_roll = false;  // the end constraint is the end frame's position and x axis (five
                               // constraints): the module picks its own roll about the tangent
};

/// One module's task: its own chain, its stretch of the curve and the candidate frames at both
/// of its ends. With several candidates it is a survey (Survey()); with one start and one end,
/// a solve of that segment (Solve()), optionally from the survey's fit and configuration.
struct ModuleTask {
  int index = 0;                 // module number, 0-based
  ModuleKind kind = ModuleKind::kFull;
  Chain chain;                   // the module's joints, based at its start frame
  Backbone stretch;              // the curve points the module may cover (world)
  std::vector<EndFrame> starts;  // candidate base frames
  std::vector<EndFrame> ends;    // candidate end frames (none for a partial module)
  std::vector<ModuleVector> start_fits;  // survey: per start, its grid fit when already made
                                         // over this stretch (empty: fit it here)
  ModuleSettings settings;
  ModuleVector q_fit;            // solve: the survey's fit from this start (empty: fit here)
  ModuleVector q_seed;           // solve: the survey's configuration reaching this end
  ModuleVector near_arcs;        // solve: where its link ends' nearest points were (arc from the
                                 // start; a control tick's, from its previous answer): searched
                                 // near there, not over the whole segment (empty: everywhere)
  bool inject_fault = false;     // testing: the controller throws (fault handling)
};

/// The work one controller did: CPU time on its own thread, and link-end positions evaluated
/// (by grid fits, reachability tests, WLN and refinement alike).
struct Load {
  double cpu_seconds = 0;
  long evaluations = 0;
  Load& operator+=(const Load& o) {
    cpu_seconds += o.cpu_seconds;
    evaluations += o.evaluations;
    return *this;
  }
};

/// CPU time of the calling thread (s): what a controller's work costs, whatever else runs.
double ThreadCpuSeconds();

/// One pair of candidate frames a module reached in its survey.
struct Edge {
  int start = 0;    // index into the task's starts
  int end = -1;     // index into the task's ends (-1: a partial module, no end)
  double cost = 0;  // shape cost of q: squared link-end distances to the segment between them
  ModuleVector q;   // the tested configuration (meets the end frame to the test's tolerance)
  Pose reached;     // its end frame (world): the end candidate's, or with a free end roll the
                    // roll the module took there
};

/// A module controller's answer to a survey.
struct Survey {
  int index = 0;
  std::vector<ModuleVector> fits;  // per start: the grid fit from it
  std::vector<Edge> edges;         // the reached pairs
  int tests = 0;                   // reachability tests run
  Load load;
};

/// A module controller's answer to a solve.
struct ModuleSolution {
  int index = 0;
  ModuleVector q_fit;                        // after the grid fit (rad)
  ModuleVector q;                            // final (rad)
  SolveStatus status = SolveStatus::kNotRun;  // of the end constraints
  double fit_cost = 0;                       // sum of squared distances (Eq. 3), all windows
  int wln_iterations = 0;
  int refine_iterations = 0;
  int starts = 0;                            // extra starts run
  double shape_cost_fit = 0, shape_cost = 0;  // squared link-end distances to the segment (the
                                              // fit's: 0 for a seeded task without extra starts)
  double pos_error = 0;                      // |end - target| (model units)
  double rot_error = 0;                      // angle between end and target frames (rad; the
                                             // x axes' angle when the end roll is free)
  bool repaired = false;                     // re-solved from the upstream frame actually reached
  ModuleVector near_arcs;                    // the link ends' nearest points on the segment (arc
                                             // from the start; refined solves): the next tick's
  std::string message;                       // why, when not converged
  Load load;
};

/// Bytes of a value and back: exactly the value (bit for bit). Decode throws
/// std::invalid_argument on truncated or malformed bytes.
std::vector<std::uint8_t> Encode(const ModuleTask& task);
std::vector<std::uint8_t> Encode(const Survey& survey);
std::vector<std::uint8_t> Encode(const ModuleSolution& solution);
ModuleTask DecodeTask(const std::vector<std::uint8_t>& bytes);
Survey DecodeSurvey(const std::vector<std::uint8_t>& bytes);
ModuleSolution DecodeSolution(const std::vector<std::uint8_t>& bytes);

}  // namespace hyperfit
