// The figure-grade stills of a run (final.png, still_<k>.png): a top and a side view of the
// robot with the desired curve, the segment and module ends and the tip targets, a title, a
// legend and a scale bar.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/sim/robot_state.h"
#ifdef HYPERFIT_SIM_HAVE_RENDER
#include "hyperfit/render/image.h"
#include "hyperfit/render/renderer.h"
#endif

namespace hyperfit {

/// What a still shows: the desired curve, the segment ends (Eq. 1 points), the module ends
/// and the tip targets, on top of the robot.
struct StillContent {
  const Backbone* curve = nullptr;
  std::vector<Eigen::Vector3d> segment_ends, module_ends, tip_targets;
  std::string title;
};

#ifdef HYPERFIT_SIM_HAVE_RENDER

/// A sphere marker of radius r at p.
Marker Sphere(const Eigen::Vector3d& p, double r, std::array<float, 4> rgba);

/// The still's size: 1280 x 960, smaller (4:3) if the model's offscreen buffer is.
std::pair<int, int> StillSize(const mjModel* m);

/// The still of `robot` (simulating `chain`) showing `c` at time t, drawn by `r` (of StillSize).
Image RenderStill(OffscreenRenderer& r, const Chain& chain, const RobotState& robot, const StillContent& c,
                  double t);

#endif  // HYPERFIT_SIM_HAVE_RENDER

}  // namespace hyperfit
