#include "compose.h"

#include <algorithm>
#include <cmath>

namespace hyperfit {
namespace {

// the robot from one solution per module along r->junctions: base, q, module reports
void Compose(const Chain& chain, int module_joints, const Backbone& curve, const ModuleSolution* sols,
             SchemeResult* r) {
  const Segmentation& seg = r->segmentation;
  const int m = static_cast<int>(seg.kinds.size());
  r->base = r->junctions[0].frame * chain.root_offset().Inverse();
  r->q.assign(chain.joints(), 0.0);
  r->modules.resize(m);
  for (int j = 0; j < m; ++j) {
    ModuleReport& mr = r->modules[j];
    mr.kind = seg.kinds[j];
    mr.first_joint = j * module_joints;
    mr.solution = sols[j];
    if (j < seg.controlled()) {
      const int a = r->junctions[j].index;
      const int b = j < seg.full ? r->junctions[j + 1].index : seg.end_index[j];
      mr.segment_length = curve.arc(b) - curve.arc(a);
    }
  }
  Assemble(r->modules, &r->q);
}

// junction frames `turned`..full: their points and tangents, the rolls the modules took
void TurnJunctionRolls(const Chain& chain, int module_joints, int turned, SchemeResult* r) {
  ChainData data(chain);
  ForwardKinematics(chain, r->base, r->q.data(), &data);
  for (int j = std::max(1, turned); j <= r->segmentation.full; ++j) {
    Pose& F = r->junctions[j].frame;
    const Eigen::Matrix3d& R = data.frames[j * module_joints].R;
    F.R = MinimalRotation(R.col(0), F.R.col(0)) * R;
  }
}

}  // namespace

PathPick BestPath(const Segmentation& seg, const std::vector<ModuleSolution>& sols, size_t paths) {
  const int m = static_cast<int>(seg.kinds.size());
  PathPick pick;
  double best_cost = INFINITY;
  for (size_t k = 0; k < paths; ++k) {
    bool met = true;
    double cost = 0;
    for (int j = 0; j < seg.controlled(); ++j) {
      const ModuleSolution& s = sols[k * m + j];
      met = met && (seg.kinds[j] != ModuleKind::kFull || s.status == SolveStatus::kConverged);
      cost += s.shape_cost;
    }
    if (met && cost < best_cost) {
      best_cost = cost;
      pick.best = k;
    }
  }
  pick.met = std::isfinite(best_cost);
  return pick;
}

void AssembleAnswers(const Chain& chain, int module_joints, const Backbone& curve,
                     const std::vector<ModuleSolution>& sols, size_t best, int turned, SchemeResult* r) {
  const size_t m = r->segmentation.kinds.size();
  Compose(chain, module_joints, curve, &sols[best * m], r);
  for (size_t j = 0; j < m; ++j)
    for (size_t k = 0; k * m < sols.size(); ++k) r->load.modules[j] += sols[k * m + j].load;
  if (r->free_roll) TurnJunctionRolls(chain, module_joints, turned, r);
}

}  // namespace hyperfit
