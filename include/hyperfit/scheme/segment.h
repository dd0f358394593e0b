// The main controller's first stage: Eq. 1's segmentation, the junction candidates around it,
// and the module tasks that carry them.
#pragma once

#include <vector>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/scheme/params.h"
#include "hyperfit/scheme/task.h"

namespace hyperfit {

/// Eq. 1's segmentation of one curve for one robot (world frame).
struct Segmentation {
  std::vector<ModuleKind> kinds;        // per module
  std::vector<int> end_index;           // curve point at each segment end (-1: uncontrolled)
  std::vector<Pose> frames;             // Eq. 1's frames 0..m (0: module 1's base)
  std::vector<double> segment_length;   // arc length of each segment
  double covered_length = 0;            // arc length of the curve the robot covers
  double ignored_length = 0;            // arc length beyond the robot (ignored, reported)
  int controlled_modules = 0;           // modules with a full segment
  int full = 0;                         // modules 0..full-1 are full
  double tip_min_arc = 0;               // the least arc length of the tip Eq. 1 allows: the sum
                                        // over the full modules of (module length - epsilon)
  bool partial = false;                 // ... and module `full` is partial
  /// Modules with a segment to fit: the full ones and the partial one.
  int controlled() const { return full + (partial ? 1 : 0); }
};

/// Splits `curve` into one segment per module of `chain`, each at most the module's length and
/// within epsilon of it (Eq. 1), from the curve's first point. Frame j sits at the end of
/// segment j, turned from frame j-1 by the minimal rotation that takes its x axis onto the curve
/// tangent; frame 0 is the robot base E_{-1} = X_WB * root offset. Throws std::invalid_argument
/// if the point spacing exceeds epsilon or the modules do not tile the chain.
Segmentation Segment(const Chain& chain, const Backbone& curve, const Pose& X_WB, const SchemeParams& params);

/// Frame at curve point `index` turned from `prev` by the minimal rotation taking its x axis
/// onto the curve tangent there (Eq. 1's frame construction).
Pose NextFrame(const Backbone& curve, const Pose& prev, int index);

/// The candidate frames of every junction: layer 0 the base, layer j the end of module j-1, up
/// to layer `full`. Indices are points of the whole curve.
using Layers = std::vector<std::vector<EndFrame>>;

/// Eq. 1's own junctions: one candidate per layer.
Layers PaperJunctions(const Segmentation& seg);

/// Where one layer's candidates sit: points of the curve, and rolls about the tangent there.
struct LayerSpec {
  std::vector<int> points;
  std::vector<double> rolls;  // rad, from Eq. 1's frame at the point
};

/// The candidate frames of `spec` (one spec per layer): at each point, Eq. 1's frame there (the
/// minimal rotation from the previous Eq. 1 frame taking its x axis onto the tangent; the
/// base: frame 0) turned by each roll. Points outside the curve, or not strictly between the
/// neighbouring layers' Eq. 1 points, and tip points short of tip_min_arc, are dropped (a layer
/// keeps at least Eq. 1's).
Layers CandidateFrames(const Backbone& curve, const Segmentation& seg, const std::vector<LayerSpec>& spec);

/// The roll of candidate `e` of layer j about the tangent from Eq. 1's frame at its point
/// (rad, [0, 2 pi)).
double RollOf(const Backbone& curve, const Segmentation& seg, int j, const EndFrame& e);

/// Module j's task: its chain, the stretch of `curve` its candidates span and the candidates of
/// layers j (starts) and j + 1 (ends; none for a partial module), re-indexed to the stretch.
ModuleTask MakeTask(const Chain& chain, const Backbone& curve, const Segmentation& seg, const Layers& layers, int j,
                    int module_joints, const ModuleSettings& settings);

/// The same task narrowed to one start and one end (a solve), with the survey's seeds.
ModuleTask Narrow(const ModuleTask& task, int start, int end, const ModuleVector& q_fit, const ModuleVector& q_seed);

}  // namespace hyperfit
