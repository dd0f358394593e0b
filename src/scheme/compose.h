// The main controller's assembly of a solve or a tick: the best path's answers, the robot
// composed from them, the junction rolls the modules took.
#pragma once

#include <cstddef>
#include <vector>

#include "hyperfit/scheme/scheme.h"

namespace hyperfit {

/// The path whose modules all met their end frames at the least shape cost (else the first).
struct PathPick {
  size_t best = 0;
  bool met = false;  // its modules all met their ends
};

/// The pick among `paths` paths of answers `sols` (one per module of `seg`, path by path).
PathPick BestPath(const Segmentation& seg, const std::vector<ModuleSolution>& sols, size_t paths);

/// The robot assembled from path `best`'s answers of `sols` (one per module, path by path)
/// along r->junctions: the base (the base roll may have turned), q and the module reports;
/// every path's work counts. With r->free_roll, the frames of junctions `turned`..full keep
/// their points and tangents and take the rolls the modules reached there.
void AssembleAnswers(const Chain& chain, int module_joints, const Backbone& curve,
                     const std::vector<ModuleSolution>& sols, size_t best, int turned, SchemeResult* r);

}  // namespace hyperfit
