// The stages of a control tick (Scheme::Track) besides its module solves: whether the previous
// junctions carry over, where they sit on the moved curve, the tick's runs, and which result
// the tick keeps.
#pragma once

#include <vector>

#include "hyperfit/scheme/scheme.h"

namespace hyperfit {

/// Whether a tick on a curve segmented into `seg` can start from `previous`: the same modules,
/// one junction per full module end, an answer for each of the chain's `joints` and modules.
bool KeepsJunctions(const Segmentation& seg, const SchemeResult& previous, int joints);

/// The previous junction choice on the moved curve: junction 0 at `base_frame`, each other at
/// its previous shift from Eq. 1's point with its frame turned onto the new tangent by the
/// minimal rotation (the roll kept).
std::vector<EndFrame> KeptJunctions(const Backbone& curve, const Segmentation& seg, const SchemeResult& previous,
                                    const Pose& base_frame);

/// The junctions' points of the last Solve's choice (`previous.planned`) on the moved curve.
std::vector<int> PlannedJunctions(const Backbone& curve, const Segmentation& seg, const SchemeResult& previous);

/// The first module of each of tick `tick`'s runs, then the module count: about six full
/// modules a run, their first junctions shifted by one every other tick; the last run holds
/// the last full module and whatever follows it.
std::vector<int> TickRuns(const Segmentation& seg, int tick);

/// The tick's result `tick` (module shape RMS `rms`), or `again` (the junctions chosen again)
/// when all its modules met their ends with a smaller RMS; `tick` counts the work of `again`.
SchemeResult KeepBetter(SchemeResult tick, SchemeResult again, double rms);

}  // namespace hyperfit
