// Curves a robot configuration makes: a spline through its base point and link ends, so that the
// configuration itself fits the curve exactly (shape RMS 0: a known optimum).
#pragma once

#include <random>
#include <vector>

#include <Eigen/Core>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/model/pose.h"

namespace hyperfit {

/// How the Catmull-Rom spline is parametrized: knot intervals |P_{i+1} - P_i|^alpha.
enum class CatmullRom {
  kUniform,      // alpha 0
  kCentripetal,  // alpha 1/2 (no cusps or self-intersections within a span)
};

/// A Catmull-Rom spline through `knots` (at least two, consecutive ones distinct), as cubic
/// Hermite spans: the interior velocities are Catmull-Rom's, the first is along `start_dir`
/// (normalized, then scaled by the first chord) and the last is the last chord. Each span is
/// sampled at (nearly) uniform arc-length spacing of at most about `spacing`, every sample on
/// the spline and every knot one of the samples; the tangents are the spline's exact ones.
/// Throws std::invalid_argument on fewer than two knots, a repeated knot, non-finite values, a
/// zero start direction or spacing <= 0.
Backbone CatmullRomBackbone(const std::vector<Eigen::Vector3d>& knots, const Eigen::Vector3d& start_dir, double spacing,
                            CatmullRom kind = CatmullRom::kUniform);

/// The origins of frames E_{-1} .. E_{n-1} of `chain` at `q` with the root body at X_WB: the
/// base point (the first joint's anchor), every later joint's anchor and the tip.
std::vector<Eigen::Vector3d> LinkEnds(const Chain& chain, const Pose& X_WB, const std::vector<double>& q);

/// A joint vector uniform in [-amplitude, amplitude] intersected with each joint's limits
/// (rad); one uniform draw per joint, so the same `rng` state gives, at every amplitude, the
/// same configuration scaled (where the limits do not cut it).
std::vector<double> RandomJoints(const Chain& chain, double amplitude, std::mt19937_64& rng);

/// A curve made by a robot configuration.
struct RobotMadeCurve {
  std::vector<double> q;              // the configuration that made it
  Pose base;                          // X_WB: the root body's pose it was made at
  std::vector<Eigen::Vector3d> ends;  // LinkEnds: the knots of the spline
  Backbone curve;                     // CatmullRomBackbone through them, along the base's x
                                      // axis at the start
};

/// The curve `chain` makes at `q` with its root body at X_WB: CatmullRomBackbone through its
/// link ends, starting along the chain base frame's x axis, sampled at `spacing`.
RobotMadeCurve RobotMadeBackbone(const Chain& chain, const Pose& X_WB, const std::vector<double>& q, double spacing,
                                 CatmullRom kind = CatmullRom::kUniform);

}  // namespace hyperfit
