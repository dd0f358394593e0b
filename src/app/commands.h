// The hyperfit subcommands (thin wrappers over the library; main.cc parses the command line).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "hyperfit/curve/motion.h"
#include "hyperfit/io/report.h"
#include "hyperfit/io/scenario.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/model/mujoco_util.h"
#include "hyperfit/model/snake_generator.h"
#include "hyperfit/scheme/scheme.h"

namespace hyperfit {

/// Exit codes.
constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;    // a run that failed or diverged
constexpr int kExitBadInput = 2;  // bad scenario, model, option or curve

/// An error in the user's input (reported on one line, exit code 2).
struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Command-line overrides of scenario values.
struct Overrides {
  std::string method;             // empty: the scenario's
  bool has_k = false;             // --k given
  int k = 0;
  bool has_threads = false;       // --threads given
  int threads = 0;
  std::vector<double> tip;        // x,y,z: move the tip after solving (paper 2.4)
  std::string junctions;          // paper (Eq. 1's only) | candidates; empty: the scenario's
  int shifts = -1, rolls = 0;     // candidate overrides (-1, 0: the scenario's)
  int bound = 0;                  // > 0: also measure the shape bound with this many random starts
};

/// A loaded, validated problem: scenario, model, chain, curve, base.
struct Problem {
  Scenario scenario;
  MjModelPtr model;
  Chain chain;
  Backbone curve;
  Pose base;
};

/// Checks that `dir` is a folder that can be made and written (probing, then removing what the
/// probe made: nothing is left behind); throws
/// BadInput "<option>: <dir>: <what is wrong>".
void CheckOutputFolder(const std::string& option, const std::string& dir);

/// Loads everything a scenario names; throws BadInput with a one-line message.
Problem LoadProblem(const std::string& scenario_path, const Overrides& o);

/// LoadProblem's model stage: loads p->scenario's model into p->model and p->chain and checks
/// them against the scenario's scheme (and sim/render) settings; throws BadInput.
void LoadProblemModel(Problem* p);

/// LoadProblem's curve stage: builds the scenario's curve and checks it against the chain and
/// the scheme (length, spacing); throws BadInput.
Backbone LoadProblemCurve(const Scenario& s, const Chain& chain);

/// Solves the problem's scheme; throws BadInput for parameters the robot cannot take.
SchemeResult SolveProblem(Problem& p, Scheme* scheme_out = nullptr);

/// What `hyperfit solve` prints: the scenario's solve report (and its bound and tip move when
/// asked); throws BadInput. With `keyframe`, also the solve's q as an MJCF keyframe file's text
/// (KeyframeXml: a key named after the scenario).
Json SolveJson(const std::string& scenario, const Overrides& o, std::string* keyframe = nullptr);

/// `hyperfit solve`: prints SolveJson; with a non-empty `keyframe` path, first writes the
/// keyframe file there atomically (BadInput "--keyframe: ..." if it cannot be written).
int SolveCommand(const std::string& scenario, const Overrides& o, const std::string& keyframe = "");

/// `hyperfit gen`: writes SnakeXml(spec) to `out` (stdout if empty) and, with a non-empty
/// `scene`, SceneXml to `scene` (including the robot file by its file name). Every path is
/// checked before anything is written, each file is written atomically; throws BadInput.
int GenCommand(const SnakeSpec& spec, const std::string& out, const std::string& scene);

/// Checks that `path` can be written as a file: not a folder, its folder exists and takes a
/// file; throws BadInput "<option>: <path>: <what is wrong>".
void CheckOutputFile(const std::string& option, const std::string& path);
/// A moving scenario's motion (built with the sim library); its curve and base at t = 0
/// become p's (the first cold solve's). A follow-the-leader motion without a base roll gets
/// the roll the whole path suits (ChooseBaseRoll: the slide cannot roll the base), recorded
/// in p->scenario.base. Throws BadInput.
std::unique_ptr<Motion> StartMotion(Problem* p);

int RunCommand(const std::string& scenario, const Overrides& o, const std::string& out, bool render);
int CompareCommand(const std::string& a, const std::string& b, double tol, const std::string& plot);

}  // namespace hyperfit
