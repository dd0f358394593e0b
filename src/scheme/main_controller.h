// The main controller: segments the backbone curve into module tasks (Eq. 1).
#pragma once

#include <vector>

#include "scheme/types.h"

namespace hf {

/// The segmentation of one curve for one robot, in world coordinates.
struct Segmentation {
  std::vector<ModuleTask> tasks;         // one per module, in order
  std::vector<Pose> frames;              // desired frames 0..m in world (0: module 1's base)
  std::vector<int> end_index;            // curve point index at each segment end (-1 if none)
  std::vector<double> segment_length;    // arc length of each segment
  double covered_length = 0;             // arc length of the curve the robot covers
  double ignored_length = 0;             // arc length beyond the robot (ignored, reported)
  int controlled_modules = 0;            // modules with a full segment
};

/// Moves the segment ends of `seg` to curve points `end_index` (one per full module) with
/// desired frames `frames` (0..m, world) and re-expresses every full module's task.
void SetJunctions(const Backbone& curve, const std::vector<int>& end_index, const std::vector<Pose>& frames,
                  Segmentation* seg);

/// Builds every controlled module's task (segment, target, segment length) from the junctions
/// `seg` already holds (its end indices and frames).
void BuildSegments(const Backbone& curve, Segmentation* seg);

/// Frame at curve point `index` turned from `prev` by the minimal rotation taking its x axis
/// onto the curve tangent there (Eq. 1's frame construction).
Pose NextFrame(const Backbone& curve, const Pose& prev, int index);

/// Splits `curve` (world) into one segment per module of `chain`, each at most the module's
/// length and within epsilon of it (Eq. 1), starting at the curve's first point. Frame j sits
/// at the end of segment j, turned from frame j-1 by the minimal rotation that takes its x
/// axis onto the curve tangent; frame 0 is the robot base E_{-1} = X_WB * root offset.
/// Throws std::invalid_argument if the point spacing exceeds epsilon or the modules do not
/// tile the chain.
/// `segments` false: the tasks' segments are left empty (the junction planner rebuilds them;
/// BuildSegments builds Eq. 1's).
Segmentation Segment(const Chain& chain, const Backbone& curve, const Pose& X_WB, const SchemeParams& params,
                     bool segments = true);

/// Re-expresses task `task` for a module whose base actually sits at `X_W_base` (world):
/// the same world segment and the same world target, seen from the reached frame.
void RebaseTask(const Backbone& curve, const Segmentation& seg, const Pose& X_W_base, ModuleTask* task);

}  // namespace hf
