// Scenario files (YAML): what to solve, simulate and render. Every value is validated.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/curve/motion.h"
#include "hyperfit/model/pose.h"
#include "hyperfit/scheme/params.h"
#include "hyperfit/scheme/task.h"

namespace hyperfit {

/// A bad scenario: the message is one line, "<file>[:<line>]: <key>: <what is wrong>" (a CSV
/// curve file's own error names that file and its line).
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where the robot's root body sits in the world.
struct BaseSpec {
  std::string align = "tangent";  // tangent: x along the curve's initial tangent (minimal
                                  // rotation from world x); x: world axes; model: as in the MJCF
  bool has_pos = false;           // false: the curve's first point
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  double roll = 0;                // roll about the base x axis (rad) after the alignment
  bool roll_auto = true;          // roll_deg: auto (default) - with align: tangent, the main
                                  // controller chooses the roll (SchemeParams::base_roll)
  bool roll_chosen = false;       // a follow_the_leader run chose `roll` for its whole path
                                  // (ChooseBaseRoll) before it started
};

/// A tip target of the end-effector move (paper 2.4).
struct TipTarget {
  double time = 0;                  // when the move to this target starts (s)
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  bool has_approach = false;
  Eigen::Vector3d approach = Eigen::Vector3d::UnitX();
};

/// A fault injected into a simulation run (testing the fault handling; sim.faults).
struct FaultSpec {
  double time = 0;                  // simulated time at which it happens (s)
  std::string kind = "controller";  // controller: at `time` the main controller re-solves and
                                    //   module `module`'s controller throws (it keeps its
                                    //   previous target); nan_ctrl: NaN actuator commands for
                                    //   the module's joints during one step (MuJoCo's BADCTRL);
                                    //   nan_state: NaN joint velocities of the module (divergence)
  int module = 1;                   // 1-based module
};

/// Simulation settings.
struct SimSpec {
  double duration = 4.0;          // simulated time (s)
  double move_time = 2.0;         // smooth (quintic) move from the start pose to the targets (s)
  bool gravity = false;           // gravity on (-9.81 z)
  bool gravity_compensation = false;  // feed-forward qfrc_bias into qfrc_applied
  int log_every = 10;             // log one row every N steps
  double settle_tol = 1e-3;       // settled: tip within this of the kinematic solution
  std::vector<TipTarget> tip_targets;  // end-effector moves after the shape is reached
  std::vector<FaultSpec> faults;       // testing: injected faults, in time order
};

/// Off-screen rendering.
struct RenderSpec {
  int width = 640, height = 480;
  double fps = 10;                // frames per simulated second written as PNG
  std::string camera;             // a model camera name, or empty for the free camera below
  Eigen::Vector3d lookat = Eigen::Vector3d::Zero();
  double distance = 40, azimuth = 90, elevation = -90;  // degrees (mjvCamera)
  bool video = true;              // MP4 through ffmpeg when it is installed
};

/// A whole scenario.
struct Scenario {
  std::string path;          // the scenario file
  std::string name;          // scenario name (default: file stem)
  std::string description;
  std::string model;         // MJCF scene or robot (resolved relative to the scenario)
  CurveSpec curve;           // the desired curve (curve/motion.h)
  MotionSpec motion;         // curve.motion: how the curve moves (type "" when static)
  ControlSpec control;       // control: the control loop's rate
  BaseSpec base;
  SchemeParams scheme;
  SimSpec sim;
  RenderSpec render;
};

/// Loads and validates a scenario file. Throws ScenarioError.
Scenario LoadScenario(const std::string& path);

/// Builds the scenario's curve (world). Throws ScenarioError naming the curve key.
Backbone BuildCurve(const Scenario& s);

/// The robot root body's world pose for the scenario (`model_base`: the MJCF's own).
Pose BuildBase(const Scenario& s, const Backbone& curve, const Pose& model_base);

/// The scenario's motion (curve.motion) for its curve (BuildCurve), base (BuildBase) and the
/// robot's length: Motion's constructor with morph's target curve checked as BuildCurve checks
/// the curve. Throws ScenarioError "<file>: <key>: <what is wrong>".
Motion BuildMotion(const Scenario& s, const Backbone& curve, const Pose& base, double robot_length);

}  // namespace hyperfit
