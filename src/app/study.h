// `hyperfit study`: the scheme on many random reachable Bézier curves (success rate, failure
// modes, tip errors, shape, time), or with --reachable on curves robot configurations make
// (every comparison method; the optimum known: shape RMS 0).
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace hyperfit {

/// How random curves are made (see RandomReachableBezier).
struct CurveGenerator {
  int degree = 6;                  // Bézier degree: degree + 1 control points
  double min_length = 1.00;        // arc length drawn uniformly in [min, max] x robot length
  double max_length = 1.25;
  double max_turn_deg = 60;        // turn of the control polygon at each control point
  double step_spread = 0.5;        // control polygon legs: mean leg x U(1 - spread, 1 + spread)
  double max_curvature = 0.30;     // reject curves bending tighter (1/model units); paper_2d: 0.28
  bool planar = false;             // true: the walk stays in the x-y plane
};

/// One random curve.
struct RandomCurve {
  std::vector<Eigen::Vector3d> control;  // control points, the first at the origin
  double length = 0;                     // arc length
  double max_curvature = 0;              // largest curvature along the curve
  int rejected = 0;                      // walks drawn and rejected before this one
};

/// A random degree-`g.degree` Bézier curve for a robot of length `robot_length`, made by a
/// bounded random walk of its control polygon: it starts at the origin heading along +x; each
/// leg turns from the previous one by an angle uniform in [0, max_turn] about a random axis
/// normal to it (in the x-y plane if planar) and has a length uniform in the spread around
/// the mean; the polygon is then scaled about the origin so that the curve's arc length is
/// uniform in [min_length, max_length] x robot_length (so every module has a full segment);
/// a walk whose curve bends tighter than max_curvature is drawn again (up to 100000 times, then
/// the last walk is kept). Deterministic in `rng`.
RandomCurve RandomReachableBezier(const CurveGenerator& g, double robot_length, std::mt19937_64& rng);

/// Options of `hyperfit study`.
struct StudyOptions {
  std::string scenario;    // the robot and scheme settings (its curve is not used)
  int curves = 100;
  std::uint64_t seed = 1;
  std::string method;      // empty: the scenario's
  int k = 0;               // 0: the scenario's
  std::string junctions;   // paper (Eq. 1's only) | candidates; empty: the scenario's
  int shifts = -1, rolls = 0;  // candidate overrides (-1, 0: the scenario's)
  int shape_starts = 0;    // > 0: also check the shape against the single method and the bound
                           // (best of this many random starts per module, same junctions)
  int repeat = 3;          // with shape_starts: each curve's solve and the plain scheme's timed
                           // this many times, alternately; the fastest of each is kept
  int jobs = 0;            // curves solved at the same time (0: all cores)
  int threads = 1;         // module-controller threads of each solve (the plain scheme's too)
  std::string json;        // write the full report (every curve) here
  CurveGenerator generator;
  bool progress = false;
  bool reachable = false;                      // robot-made curves (RobotMadeBackbone), every method
  std::vector<double> amplitudes_deg{10, 25, 45};  // --reachable: joint amplitudes (deg), (0, 90]
};

/// Runs the study; prints a summary on stdout (with `reachable`: a Markdown table per amplitude
/// and method). Returns the exit code.
int StudyCommand(const StudyOptions& o);

}  // namespace hyperfit
