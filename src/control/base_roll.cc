#include "hyperfit/control/base_roll.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "hyperfit/scheme/scheme.h"

namespace hyperfit {

BaseRollChoice ChooseBaseRoll(const Chain& chain, SchemeParams params, const Motion& motion, int rolls, int samples) {
  if (rolls < 1 || samples < 1) throw std::invalid_argument("ChooseBaseRoll: rolls and samples must be >= 1");
  params.base_roll = false;
  Scheme scheme(chain, params);
  // the motion's curves, sampled once: the roll turns the base, not the curve
  std::vector<Motion::Sample> at;
  for (int k = 0; k < samples; ++k) at.push_back(motion.At(samples > 1 ? motion.duration() * k / (samples - 1) : 0.0));
  BaseRollChoice choice;
  choice.samples = samples;
  for (int i = 0; i < rolls; ++i) {
    RollScore score;
    score.roll = 2 * M_PI * i / rolls;
    const Eigen::Matrix3d turn = AxisRotation(Eigen::Vector3d::UnitX(), score.roll);
    for (const Motion::Sample& s : at) {
      Pose X = s.base;
      X.R = X.R * turn;
      const SchemeResult r = scheme.Solve(s.curve, X);
      if (!r.all_met) continue;
      ++score.met;
      score.mean_rms += r.shape.rms;
      score.worst_rms = std::max(score.worst_rms, r.shape.rms);
    }
    if (score.met > 0) score.mean_rms /= score.met;
    choice.scores.push_back(score);
  }
  // most samples met, then the least mean shape RMS
  const auto best = std::min_element(choice.scores.begin(), choice.scores.end(), [](const RollScore& a, const RollScore& b) {
    return a.met != b.met ? a.met > b.met : a.mean_rms < b.mean_rms;
  });
  choice.roll = best->roll;
  return choice;
}

}  // namespace hyperfit
