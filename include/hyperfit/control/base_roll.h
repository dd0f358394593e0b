// The base roll a whole motion suits: a robot bolted to a slide cannot roll its base, so the
// roll is chosen once, before the motion, for every curve the motion will ask for.
#pragma once

#include <vector>

#include "hyperfit/curve/motion.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/scheme/params.h"

namespace hyperfit {

/// How one candidate roll did over the motion's samples.
struct RollScore {
  double roll = 0;       // about the base x axis, from the motion's base (rad)
  int met = 0;           // samples whose cold solve met every junction
  double mean_rms = 0;   // mean shape RMS of those solves (link ends to the curve)
  double worst_rms = 0;  // their largest
};

/// The candidates' scores and the chosen one.
struct BaseRollChoice {
  double roll = 0;               // the chosen roll (rad), in [0, 2 pi)
  std::vector<RollScore> scores;  // every candidate, in roll order
  int samples = 0;               // curves of the motion each candidate was solved on
};

/// Solves the motion's curves at `samples` times spread over its duration with the base turned
/// by each of `rolls` rolls about its x axis (evenly over a full turn) and held, and picks the
/// roll whose solves meet every junction most often, then the least mean shape RMS. The base
/// roll of `params` is ignored (held). Throws what Scheme throws.
BaseRollChoice ChooseBaseRoll(const Chain& chain, SchemeParams params, const Motion& motion, int rolls = 24,
                              int samples = 5);

}  // namespace hyperfit
