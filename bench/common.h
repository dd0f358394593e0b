// Shared fixtures of the benchmark binary: the paper problems, generated snakes, helpers.
#pragma once

#include <string>
#include <vector>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/io/scenario.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/model/mujoco_util.h"
#include "hyperfit/scheme/scheme.h"

namespace hyperfit::bench {

/// A robot, a curve and the base pose: everything Scheme::Solve needs.
struct Problem {
  std::string name;
  Scenario scenario;  // paper problems only
  MjModelPtr model;
  Chain chain;
  Backbone curve;
  Pose base;
};

/// The paper's curves (Eqs. 10, 11) on models/snake24.xml, from scenarios/paper_{2d,3d}.yaml.
/// curve: 2 or 3. Built once.
const Problem& Paper(int curve);

/// A generated yaw-pitch snake of `joints` joints (links 1.5, modules of 8) along a helix of the
/// robot's length, base at the helix start, x along its tangent. Built once per size. Beyond 96
/// joints (MuJoCo's XML nesting limit) the chain is 96-joint snakes joined (Chain::Concat) and
/// `model` is null.
const Problem& HelixSnake(int joints);

/// Largest difference (axes, link poses, limits) between two generated 48-joint snakes joined
/// by Chain::Concat and the generated 96-joint snake (0 up to rounding).
double CheckConcat();

/// Scheme parameters of the paper (scenario values) with method, k, threads, module size.
SchemeParams PaperParams(Method method, int k, int threads, int module_joints = 8);

/// Hardware threads (at least 1).
int Cores();

/// Heap allocation counters (global operator new and malloc/calloc/realloc of the process).
struct AllocCount {
  long news = 0;     // operator new / new[] calls
  long mallocs = 0;  // malloc / calloc / realloc calls (includes those made by operator new)
};
AllocCount Allocations();

}  // namespace hyperfit::bench
