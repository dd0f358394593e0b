#include "scheme/junction_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>

namespace hf {
namespace {

// A junction candidate in the beam: where it sits, its frame, and the best way there.
struct Node {
  int index = 0;       // curve point
  Pose frame;          // desired frame (world); the next module's base
  Pose propagate;      // frame the next junction's minimal rotation starts from
  int unreached = 0;   // modules on the way that failed the test
  double cost = 0;     // sum of the tested modules' shape costs on the way
  int parent = -1;     // node in the previous layer
  ModuleVector q;      // the tested configuration of the module ending here
  ModuleVector q_fit;  // coarse fit of the next module from here (empty until computed)
};

bool Better(const Node& a, const Node& b) {
  return a.unreached != b.unreached ? a.unreached < b.unreached : a.cost < b.cost;
}

struct Plan {
  double roll = 0;                        // roll offset of the frames (rad)
  std::vector<std::vector<Node>> layers;  // junction 0..F
  int tests = 0;
};

}  // namespace

JunctionPlan PlanJunctions(const Backbone& curve, const SchemeParams& params, ThreadPool* pool, Segmentation* seg) {
  const auto t0 = std::chrono::steady_clock::now();
  const JunctionParams& jp = params.junctions;
  JunctionPlan plan;
  int full = 0;  // modules 0..full-1 have full segments
  while (full < static_cast<int>(seg->tasks.size()) && seg->tasks[full].kind == ModuleKind::kFull) ++full;
  if (!jp.feasible || full == 0 || curve.size() < 3) return plan;

  std::vector<int> paper(full + 1, 0);
  for (int j = 1; j <= full; ++j) paper[j] = seg->end_index[j - 1];
  const double spacing = curve.arc(1) - curve.arc(0);
  const int pts = std::max(1, static_cast<int>(std::lround(jp.shift_step / spacing)));
  const int steps = static_cast<int>(std::floor(jp.shift_max / (pts * spacing) + 1e-9));
  const int rolls = std::max(1, jp.rolls);
  const int beam = std::max(1, jp.beam);
  WlnParams wp = params.wln;
  wp.bounded = true;
  wp.max_iterations = jp.test_iterations;
  wp.priority_weight = 0;  // a failed test needs no position-first pass

  // a reachability test: bounded WLN from the coarse fit towards `target` (module base frame)
  auto test = [&](WlnSolver& wln, const Chain& chain, const Pose& target, const ModuleVector& q_fit,
                  ModuleVector* q) {
    if (target.p.norm() >= chain.length()) return false;
    const WlnResult w = wln.Solve(chain, target, wp, q_fit.data(), q->data());
    return w.pos_error <= jp.test_tol && w.rot_error <= jp.test_tol;
  };

  // the roll offsets: `rolls` first; if none reaches every module, the rest of max_rolls
  std::vector<double> angles;
  for (int r = 0; r < rolls; ++r) angles.push_back(M_PI * r / rolls);
  std::vector<Plan> plans;
  // one roll: beam search over junctions 1..F
  std::function<void(int)> Expand = [&](int r) {
    GridFitter fitter;
    FitParams fp = params.fit;
    fp.commit = 0;
    Plan& P = plans[r];
    P.roll = angles[r];
    P.layers.resize(full + 1);
    Node root;
    root.propagate = seg->frames[0];
    root.propagate.R = root.propagate.R * AxisRotation(Eigen::Vector3d::UnitX(), angles[r]);
    root.frame = jp.base_roll ? root.propagate : seg->frames[0];
    P.layers[0].push_back(root);
    for (int j = 1; j <= full; ++j) {
      const bool last = j == full;
      const Chain& chain = seg->tasks[j - 1].chain;
      const int n = chain.joints();
      fp.k = std::min(jp.test_k, n);
      std::vector<int> ends;
      for (int k = 0; k <= (last ? 0 : 2 * steps); ++k) {
        const int s = (k + 1) / 2 * (k % 2 ? 1 : -1);  // nearest Eq. 1's point first: 0, +1, -1, ...
        const int idx = paper[j] + s * pts;
        if (last || (idx > 0 && idx < paper[j + 1] - 1)) ends.push_back(idx);
      }
      if (ends.empty()) ends.push_back(paper[j]);  // segments of a few points: Eq. 1's only
      WlnSolver wln(chain);
      ChainData data(chain);
      const int far = *std::max_element(ends.begin(), ends.end());
      std::vector<Node> layer;
      for (int pi = 0; pi < static_cast<int>(P.layers[j - 1].size()); ++pi) {
        Node& p = P.layers[j - 1][pi];
        if (far <= p.index + 1) continue;
        // one coarse fit per base serves every end candidate (the fit runs from the base)
        const Pose X_base = p.frame.Inverse();
        const Backbone segment = curve.Slice(p.index, far).Transformed(X_base);
        if (p.q_fit.size() != n) {
          p.q_fit.resize(n);
          fitter.Fit(chain, segment, fp, p.q_fit.data());
        }
        int reached = 0;
        for (const int e : ends) {
          if (e <= p.index + 1) continue;
          if (jp.reached_per_base > 0 && reached >= jp.reached_per_base) break;
          Node c;
          c.index = e;
          c.frame = c.propagate = NextFrame(curve, p.propagate, e);
          c.parent = pi;
          c.q = p.q_fit;
          const bool t = test(wln, chain, X_base * c.frame, p.q_fit, &c.q);
          ++P.tests;
          c.unreached = p.unreached + (t ? 0 : 1);
          reached += t ? 1 : 0;
          c.cost = p.cost + ShapeCost(chain, segment, c.q.data(), &data);
          // one node per curve point: the best way there
          auto same = std::find_if(layer.begin(), layer.end(), [&](const Node& x) { return x.index == e; });
          if (same == layer.end()) layer.push_back(std::move(c));
          else if (Better(c, *same)) *same = std::move(c);
        }
      }
      std::sort(layer.begin(), layer.end(), Better);
      if (static_cast<int>(layer.size()) > beam) layer.resize(beam);
      P.layers[j] = std::move(layer);
    }
  };
  auto run = [&](size_t from) {
    plans.resize(angles.size());
    pool->Run(static_cast<int>(angles.size() - from), [&](int, int i) { Expand(static_cast<int>(from) + i); });
  };
  run(0);
  auto best_of = [&] {
    int best = -1;
    for (size_t r = 0; r < plans.size(); ++r) {
      const auto& L = plans[r].layers[full];
      if (L.empty()) continue;
      if (best < 0 || Better(L[0], plans[best].layers[full][0])) best = static_cast<int>(r);
    }
    return best;
  };
  int best = best_of();
  if ((best < 0 || plans[best].layers[full][0].unreached > 0) && jp.max_rolls > rolls) {
    const size_t from = angles.size();
    for (int r = 0; r < jp.max_rolls; ++r) {
      const double a = M_PI * r / jp.max_rolls;
      bool tried = false;
      for (size_t i = 0; i < from; ++i) tried = tried || std::abs(angles[i] - a) < 1e-12;
      if (!tried) angles.push_back(a);
    }
    run(from);
    best = best_of();
    plan.escalated = true;
  }
  for (const Plan& x : plans) plan.tests += x.tests;
  if (best < 0) return plan;  // no candidate at all: keep Eq. 1's junctions
  const Plan& P = plans[best];
  plan.unreached = P.layers[full][0].unreached;
  if (plan.unreached > 0) {
    // no plan reaches every module: Eq. 1's junctions and the downstream repair do better
    // (measured on the universal-joint robot), so keep them and say so
    plan.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return plan;
  }
  std::vector<int> end_index(full);
  std::vector<Pose> frames(full + 1);
  int node = 0;
  for (int j = full; j >= 1; --j) {
    const Node& c = P.layers[j][node];
    end_index[j - 1] = c.index;
    frames[j] = c.frame;
    seg->tasks[j - 1].q_seed = c.q;
    node = c.parent;
  }
  frames[0] = P.layers[0][0].frame;
  const Node& tip = P.layers[full][0];
  plan.planned = true;
  plan.roll = P.roll;
  plan.unreached = tip.unreached;
  plan.test_shape_cost = tip.cost;
  for (int j = 1; j < full; ++j) plan.shifts.push_back(curve.arc(end_index[j - 1]) - curve.arc(paper[j]));
  SetJunctions(curve, end_index, frames, seg);
  plan.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return plan;
}

}  // namespace hf
