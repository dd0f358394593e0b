// The main controller's last stage: the whole robot's configuration from the module answers,
// and how well it follows the curve.
#pragma once

#include <vector>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/scheme/segment.h"
#include "hyperfit/scheme/task.h"

namespace hyperfit {

/// How well a configuration follows the desired curve.
struct ShapeMetrics {
  double rms = 0, mean = 0, max = 0;  // distance of the link ends to the covered curve
  double frechet = 0;                 // discrete Fréchet distance, joint polyline vs curve
  int points = 0;                     // link ends measured
};

/// One module in the assembled robot.
struct ModuleReport {
  ModuleKind kind = ModuleKind::kFull;
  int first_joint = 0;                 // its first joint in the whole chain
  ModuleSolution solution;
  double segment_length = 0;           // arc length of its segment (the chosen junctions)
  double junction_pos_error = 0;       // assembled module end vs its chosen end frame (world)
  double junction_rot_error = 0;       // rad
  double junction_curve_distance = 0;  // assembled module end to its segment of the curve
};

/// Writes each module's q into the whole robot's (module j's joints start at first_joint).
void Assemble(const std::vector<ModuleReport>& modules, std::vector<double>* q);

/// The frame module j's base actually reaches with `q` (world).
Pose ReachedBase(const Chain& chain, const Pose& X_WB, const std::vector<double>& q, int first_joint);

/// The junction errors of every module against its chosen end frame `junctions[j + 1]`, whether
/// every controlled module met it (1e-6), and the tip's errors against the last end: fills the
/// reports; returns whether all were met.
/// `free_roll`: the orientation error is the angle of the x axes (the roll was the module's).
bool MeasureJunctions(const Chain& chain, const Pose& X_WB, const std::vector<double>& q, const Backbone& curve,
                      const std::vector<EndFrame>& junctions, bool free_roll, std::vector<ModuleReport>* modules,
                      double* tip_error, double* tip_angle_error);

/// Shape metrics of link ends [0, links) of the full chain against `curve` up to arc length
/// `covered` (world); the Fréchet distance (quadratic in the robot's length) only if `frechet`.
ShapeMetrics MeasureShape(const Chain& chain, const Pose& X_WB, const double* q, const Backbone& curve,
                          double covered, int links, bool frechet = true);

/// Discrete Fréchet distance between two polylines (Eiter & Mannila).
double DiscreteFrechet(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b);

}  // namespace hyperfit
