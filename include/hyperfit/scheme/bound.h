// A measured reference for the shape a solve's junctions allow.
#pragma once

#include <vector>

#include "hyperfit/scheme/scheme.h"

namespace hyperfit {

/// The best shape found for the junctions of a solve: every full module restarted from
/// `starts` random in-limit configurations (fixed seed; WLN, refinement and the module's extra
/// starts, no fit), the best start that meets the module's end frame kept, and the modules
/// assembled (their base frames are met, so they compose).
struct ShapeBound {
  int starts = 0;
  int modules = 0;                  // full modules
  int modules_met = 0;              // ... with at least one start meeting the end frame
  std::vector<double> q;            // assembled best-known configuration
  ShapeMetrics shape;               // of q (best of the random starts and the method's own)
  ShapeMetrics random_shape;        // of the random starts alone (the method's own where none met)
  std::vector<double> module_cost;  // best random-start shape cost per module (inf: none met)
  std::vector<double> method_cost;  // the method's own shape cost per module
};

/// Computes the ShapeBound of `r` (a solve of `curve` by `scheme`).
ShapeBound BoundShape(const Scheme& scheme, const Backbone& curve, const SchemeResult& r, int starts,
                      unsigned seed = 1);

}  // namespace hyperfit
