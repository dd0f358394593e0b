#include "hyperfit/scheme/bound.h"

#include <cmath>
#include <random>

namespace hyperfit {

ShapeBound BoundShape(const Scheme& scheme, const Backbone& curve, const SchemeResult& r, int starts, unsigned seed) {
  ShapeBound b;
  b.starts = starts;
  b.q = r.q;
  std::vector<double> q_random = r.q;
  const Segmentation& seg = r.segmentation;
  // the solve's junctions, one candidate per layer
  Layers layers;
  for (const EndFrame& e : r.junctions) layers.push_back({e});
  ModuleSettings settings = scheme.Settings();
  settings.fit_stage = false;
  settings.wln_stage = settings.refine_stage = true;
  ModuleController mc;
  std::mt19937 rng(seed);
  int links = 0;
  for (int j = 0; j < static_cast<int>(seg.kinds.size()); ++j) {
    if (seg.kinds[j] == ModuleKind::kUncontrolled) continue;
    const int first = r.modules[j].first_joint;
    const int n = r.modules[j].solution.q.size();
    links = first + n;
    if (seg.kinds[j] != ModuleKind::kFull) continue;
    ++b.modules;
    ModuleTask t = MakeTask(scheme.chain(), curve, seg, layers, j, scheme.params().module_joints, settings);
    ModuleVector own(n);
    for (int i = 0; i < n; ++i) own(i) = r.q[first + i];
    // the method's own shape cost on the same segment
    {
      ModuleTask o = t;
      o.q_fit = o.q_seed = own;
      o.settings.wln_stage = false;
      b.method_cost.push_back(mc.Solve(o).shape_cost);
    }
    double best = INFINITY;
    ModuleVector best_q = own;
    for (int s = 0; s < starts; ++s) {
      // half the starts anywhere in the limits, half near the straight pose
      const double scale = s % 2 ? 1.0 : 0.3;
      t.q_fit.resize(n);
      for (int i = 0; i < n; ++i)
        t.q_fit(i) = scale * std::uniform_real_distribution<double>(t.chain.lower(i), t.chain.upper(i))(rng);
      t.q_seed = t.q_fit;
      const ModuleSolution sol = mc.Solve(t);
      if (sol.status == SolveStatus::kConverged && sol.shape_cost < best) {
        best = sol.shape_cost;
        best_q = sol.q;
      }
    }
    b.module_cost.push_back(best);
    if (std::isfinite(best)) {
      ++b.modules_met;
      for (int i = 0; i < n; ++i) q_random[first + i] = best_q(i);
      if (best < b.method_cost.back())
        for (int i = 0; i < n; ++i) b.q[first + i] = best_q(i);
    }
  }
  b.shape = MeasureShape(scheme.chain(), r.base, b.q.data(), curve, seg.covered_length, links);
  b.random_shape = MeasureShape(scheme.chain(), r.base, q_random.data(), curve, seg.covered_length, links);
  return b;
}

}  // namespace hyperfit
