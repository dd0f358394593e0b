#include "scheme/junction_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <utility>

namespace hf {
namespace {

// A junction candidate in the beam: where it sits, its frame, and the best way there.
struct Node {
  int index = 0;       // curve point
  Pose frame;          // desired frame (world); the next module's base
  Pose propagate;      // frame the next junction's minimal rotation starts from
  double cost = 0;     // sum of the tested modules' shape costs on the way
  int parent = -1;     // node in the previous layer
  int root = 0;        // the search (root node) this node descends from: its roll and mode
  int path = -1;       // its path from the root (equal paths, equal nodes: see `expanded`)
  ModuleVector q;      // the tested configuration of the module ending here
  ModuleVector fit;    // ... and the coarse fit it started from
};

// (every node's modules passed their tests: a candidate that fails ends its path, as no plan
// through it could be applied)
bool Better(const Node& a, const Node& b) { return a.cost < b.cost; }

// the tip: the longest covered curve, then the shape
bool TipBetter(const Node& a, const Node& b) { return a.index != b.index ? a.index > b.index : a.cost < b.cost; }

// The curve the planner measures shapes on: every m-th point of the curve (its coarse fits
// and shape costs need no more; junctions and their frames stay on the full curve's points).
struct Coarse {
  // `thinned` (optional): full.Thinned(every), made by the caller
  Coarse(const Backbone& full, int every, const Backbone* thinned)
      : m(std::max(1, every)), owned(m > 1 && !thinned ? full.Thinned(m) : Backbone()),
        curve(m > 1 ? (thinned ? *thinned : owned) : full) {}
  Coarse(const Coarse&) = delete;  // `curve` may refer to `owned`
  Coarse& operator=(const Coarse&) = delete;
  int m;
  Backbone owned;
  const Backbone& curve;
  int Lo(int i) const { return i / m; }  // the coarse range covering full points [Lo, Hi]
  int Hi(int i) const { return std::min((i + m - 1) / m, curve.size() - 1); }
};

// The planner's coarse fits: at the scheme's k and commit (test_k 0: the fits the planned
// modules take as theirs, decision 23), else at test_k with non-overlapping windows
FitParams PlannerFit(const SchemeParams& params, int n) {
  FitParams fp = params.fit;
  const int k = params.junctions.test_k;
  if (k > 0) fp.commit = 0;
  fp.k = std::min(k > 0 ? k : params.fit.k, n);
  fp.commit = std::min(fp.commit, fp.k);
  return fp;
}

// The WLN solve of the reachability tests: bounded, short, given up early when far off, and
// with no position-first pass (a failed test needs none)
WlnParams TestWln(const SchemeParams& params) {
  WlnParams wp = params.wln;
  wp.bounded = true;
  wp.max_iterations = params.junctions.test_iterations;
  wp.give_up_iteration = params.junctions.give_up_iteration;
  wp.give_up_error = params.junctions.give_up_error;
  wp.priority_weight = 0;
  return wp;
}

// The planned modules take the planner's coarse fits as theirs (decision 23), unless the module
// fit is constraint-aware (end_weight: its last window needs the module's end frame, which the
// planner's fits run without)
bool SeedModules(const SchemeParams& params) {
  return params.junctions.seed_modules && !(params.fit.end_weight > 0);
}

// The reachability test of both stages: a short bounded WLN solve from `q_start` towards
// `target` (module base frame), after two necessary conditions that need no solve (the end
// within the module's length, the last link's start within the reach of the links before it).
bool Reaches(WlnSolver& wln, const Chain& chain, const Pose& target, const WlnParams& wp, double tol,
             const ModuleVector& q_start, ModuleVector* q, TaskMode mode) {
  if (target.p.norm() >= chain.length() || !WristWithinReach(chain, target)) return false;
  const WlnResult w = wln.Solve(chain, target, wp, q_start.data(), q->data(), mode);
  return w.pos_error <= tol && w.rot_error <= tol;
}

struct Plan {
  std::vector<std::vector<Node>> layers;  // junction 0..F (0: one root per roll and mode)
  int tests = 0;
};

// The guided plan (first stage): a coarse greedy fit of the whole robot along the curve,
// module after module from the base turned by `roll`, each from the junction planned before it; each junction goes to the curve point
// nearest the fitted module end (within shift_max of Eq. 1's), its frame the fitted end frame
// with the x axis turned onto the tangent (the roll the robot takes there naturally); the tip
// stays at Eq. 1's end, or as near it as Eq. 1's slack allows. Each module is then tested
// from its planned base towards its planned end, starting from the coarse fit.
struct Guided {
  double roll = 0;
  int unreached = 0;
  double cost = 0;                 // sum of the coarse fits' costs
  double test_cost = 0;            // sum of the tested configurations' shape costs
  double fit_shape_cost = 0;       // ... and of the coarse fits' (no end constraint), same segments
  std::vector<int> end_index;      // per module
  std::vector<Pose> frames;        // 0..full
  std::vector<ModuleVector> q;     // tested configurations
  std::vector<ModuleVector> fit;   // ... and the coarse fits they started from
  int tests = 0;
};

Guided GuidedPlan(const Backbone& curve, const Coarse& cs, const SchemeParams& params, const Segmentation& seg, int full,
                  const std::vector<int>& paper, double roll, double tip_back, GridFitter& fitter,
                  double bound = INFINITY) {
  const JunctionParams& jp = params.junctions;
  Guided g;
  g.roll = roll;
  g.end_index.resize(full);
  g.frames.resize(full + 1);
  g.q.resize(full);
  g.fit.resize(full);
  const WlnParams wp = TestWln(params);
  const double spacing = curve.arc(1) - curve.arc(0);
  const int shift_pts = static_cast<int>(std::floor(jp.shift_max / spacing + 1e-9));
  const int tip_pts = static_cast<int>(std::floor(tip_back / spacing + 1e-9));
  Pose root = seg.frames[0];
  root.R = root.R * AxisRotation(Eigen::Vector3d::UnitX(), roll);
  g.frames[0] = jp.base_roll ? root : seg.frames[0];
  Pose fitted = g.frames[0];  // base of the next coarse fit
  int start = 0;              // its curve point
  for (int j = 0; j < full; ++j) {
    const Chain& chain = seg.tasks[j].chain;
    const int n = chain.joints();
    const FitParams fp = PlannerFit(params, n);
    ChainData data(chain);
    // 1. the coarse fit of this module from where the previous one ended
    const int last = std::min(curve.size() - 1, curve.IndexAtArc(curve.arc(start) + chain.length()) + 1);
    if (last <= start + 1) {
      g.unreached += full - j;  // the rest is not reached either
      return g;
    }
    ModuleVector q(n);
    g.cost += fitter.Fit(chain, cs.curve, cs.Lo(start), cs.Hi(last), fitted, fp, q.data()).cost;
    if (g.cost >= bound) {
      // it can no longer be the best guided plan (its cost only grows): not worth finishing
      g.unreached += full - j;
      return g;
    }
    ForwardKinematics(chain, fitted, q.data(), &data);
    const Pose end = data.frames[n];
    // 2. the junction candidates, tested in turn until one is reached: Eq. 1's point, then
    // towards the point nearest the fitted end (within shift_max); the tip: Eq. 1's end, then
    // back by at most Eq. 1's slack
    std::vector<int> ends{paper[j + 1]};
    if (j + 1 < full) {
      const int lo = std::max(paper[j] + 2, paper[j + 1] - shift_pts), hi = std::min(paper[j + 2] - 2, paper[j + 1] + shift_pts);
      if (lo <= hi) {
        const int near = std::clamp(cs.curve.Nearest(end.p, cs.Lo(lo), cs.Hi(hi)).segment * cs.m, lo, hi);
        for (int c = 1; c <= 2; ++c) ends.push_back(paper[j + 1] + (near - paper[j + 1]) * c / 2);
      }
    } else {
      for (int back = 1; back <= tip_pts; ++back) ends.push_back(paper[j + 1] - back);
    }
    // 3. the test: from the planned base (not where the fit ended) to the planned end
    const Pose X_base = g.frames[j].Inverse();
    WlnSolver wln(chain);
    bool ok = false;
    g.end_index[j] = paper[j + 1];  // unless a candidate is reached
    g.frames[j + 1] = NextFrame(curve, end, paper[j + 1]);
    ModuleVector qt(n);
    for (size_t c = 0; c < ends.size() && !ok; ++c) {
      const int idx = ends[c];
      if (idx <= start + 1 || (c > 0 && idx == ends[c - 1])) continue;
      const Pose F = NextFrame(curve, end, idx);
      const Pose target = X_base * F;
      qt = q;
      ++g.tests;
      ok = Reaches(wln, chain, target, wp, jp.test_tol, q, &qt, TaskMode::kPose);
      if (ok || c == 0) {
        g.end_index[j] = idx;
        g.frames[j + 1] = F;
      }
    }
    g.q[j] = qt;
    g.fit[j] = q;
    g.unreached += ok ? 0 : 1;
    {
      const int end_point = std::max(g.end_index[j], start + 1);
      g.test_cost += ShapeCost(chain, g.frames[j], cs.curve, cs.Lo(start), cs.Hi(end_point), qt.data(), &data);
      g.fit_shape_cost += ShapeCost(chain, g.frames[j], cs.curve, cs.Lo(start), cs.Hi(end_point), q.data(), &data);
    }
    fitted = g.frames[j + 1];  // the next coarse fit runs from the planned junction
    start = g.end_index[j];
  }
  return g;
}

}  // namespace

bool WristWithinReach(const Chain& chain, const Pose& target) {
  const int n = chain.joints();
  if (n == 0) return false;
  // end = wrist + R_last L.p and R_end = R_last L.R, so wrist = end - R_end v with v = L.R^T L.p:
  // its component along the end's x axis is fixed, the rest turns with the roll
  const Pose& L = chain.link(n - 1);
  const Eigen::Vector3d v = L.R.transpose() * L.p;
  const double reach = chain.length() - chain.link_length(n - 1);  // the links before the last
  const Eigen::Vector3d on_axis = target.p - v.x() * target.R.col(0) - chain.root_offset().p;
  return on_axis.norm() - std::hypot(v.y(), v.z()) <= reach + 1e-9;
}

int ShapeEvery(const Backbone& curve, const JunctionParams& jp) {
  const double spacing = curve.size() > 1 ? curve.arc(1) - curve.arc(0) : 0.0;
  return spacing > 0 ? std::max(1, static_cast<int>(std::floor(jp.shape_spacing / spacing + 1e-9))) : 1;
}

JunctionPlan PlanJunctions(const Backbone& curve, const SchemeParams& params, ThreadPool* pool, Segmentation* seg,
                           const Backbone* thinned) {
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
  const double tip_back = jp.tip_slack ? full * params.epsilon : 0.0;
  const int beam = std::max(1, jp.beam);
  const WlnParams wp = TestWln(params);

  const Coarse cs(curve, ShapeEvery(curve, jp), thinned);
  std::vector<GridFitter> fitters(pool->threads());  // one per worker (they keep their grid tables)

  // stage 1, the guided plan: one coarse fit per base roll, one test per module
  std::vector<Guided> gs;
  int guided_fallback = -1;  // a guided plan that reached every module but was not accepted
  auto apply_guided = [&](const Guided& g) {
    for (int j = 0; j < full; ++j) {
      seg->tasks[j].q_seed = g.q[j];
      if (SeedModules(params)) seg->tasks[j].q_fit_seed = g.fit[j];
    }
    plan.planned = plan.guided = true;
    plan.roll = g.roll;
    plan.free_roll = true;
    plan.unreached = 0;
    plan.test_shape_cost = g.test_cost;
    plan.shifts.clear();
    for (int j = 1; j < full; ++j) plan.shifts.push_back(curve.arc(g.end_index[j - 1]) - curve.arc(paper[j]));
    plan.tip_shift = curve.arc(g.end_index[full - 1]) - curve.arc(paper[full]);
    SetJunctions(curve, g.end_index, g.frames, seg);
    plan.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  if (jp.guided && jp.free_roll) {
    const int nr = jp.base_roll ? rolls : 1;
    gs.resize(nr);
    // one after the other, each stopped once its coarse fits cost as much as the cheapest plan
    // so far that reached every module: the same choice as running all to the end, in less
    // work than running them in parallel (and the same tests on any number of threads)
    double bound = INFINITY;
    for (int r = 0; r < nr; ++r) {
      gs[r] = GuidedPlan(curve, cs, params, *seg, full, paper, M_PI * r / rolls, tip_back, fitters[0], bound);
      if (gs[r].unreached == 0) bound = std::min(bound, gs[r].cost);
    }
    int best = -1;
    for (int r = 0; r < nr; ++r) {
      plan.tests += gs[r].tests;
      if (gs[r].unreached == 0 && (best < 0 || gs[r].cost < gs[best].cost)) best = r;
    }
    // accepted when its tested shapes stay near the unconstrained fits' (else the beam search
    // runs too, and the better of the two by tested shape is taken)
    if (best >= 0 && !(gs[best].test_cost <= jp.guided_accept * gs[best].fit_shape_cost)) {
      guided_fallback = best;
      best = -1;
    }
    if (best >= 0) {
      apply_guided(gs[best]);
      return plan;
    }
  }

  // stage 2, the beam search (the guided plan missed a module, or is off)

  // the searches (roll offset, free or shared roll), in tiers: a tier runs only if the ones
  // before it reach no plan. Tier 0: the guided plan's most promising base roll alone (if it
  // ran), else every `rolls` offset; then the other `rolls` offsets; then the rest of max_rolls.
  // Free roll without a free base roll: the offset changes nothing, one search suffices. Free
  // roll also runs the shared-roll search beside it (on the 3-D paper curve it gives the
  // better shape); the better plan wins.
  struct Search {
    double roll;
    bool free;
  };
  const bool roll_matters = !jp.free_roll || jp.base_roll;
  std::vector<std::vector<Search>> tiers(1);
  auto add = [&](size_t tier, double roll) {
    if (tiers.size() <= tier) tiers.resize(tier + 1);
    tiers[tier].push_back({roll, jp.free_roll});
    if (jp.free_roll && jp.compare_shared && tier < 2) tiers[tier].push_back({roll, false});
  };
  if (!roll_matters) {
    tiers[0].push_back({0.0, true});
    if (jp.compare_shared)
      for (int r = 0; r < rolls; ++r) tiers[0].push_back({M_PI * r / rolls, false});
  } else {
    double first = -1;  // the guided plan's most promising roll
    if (gs.size() > 1) {
      int g = 0;
      for (int r = 1; r < static_cast<int>(gs.size()); ++r)
        if (gs[r].unreached < gs[g].unreached || (gs[r].unreached == gs[g].unreached && gs[r].cost < gs[g].cost)) g = r;
      first = gs[g].roll;
      add(0, first);
    }
    for (int r = 0; r < rolls; ++r)
      if (M_PI * r / rolls != first) add(first < 0 ? 0 : 1, M_PI * r / rolls);
    for (int r = 0; r < jp.max_rolls; ++r) {
      const double a = M_PI * r / jp.max_rolls;
      bool tried = a == first;
      for (int k = 0; k < rolls; ++k) tried = tried || std::abs(a - M_PI * k / rolls) < 1e-12;
      if (!tried) add(2, a);
    }
  }
  // The guided plan that reached every module stands unless the beam search finds a plan
  // reaching as far with a lower tested shape cost. A path's cost only grows junction by
  // junction, so when no plan can reach farther than the guided tip (it is at Eq. 1's end), a
  // candidate costing as much is dropped: no plan through it could win.
  double bound = INFINITY;
  if (guided_fallback >= 0 && gs[guided_fallback].end_index[full - 1] >= paper[full])
    bound = gs[guided_fallback].test_cost;
  bool dropped_any = false;
  // A node is a function of its path (root, then the curve point of each junction), and so is
  // its expansion (the candidates it reaches and their costs): the passes over a tier (shared
  // beam, then a beam per root) reuse the expansions of the paths they share (their tests are
  // not run, nor counted, again).
  struct Expansion {
    std::vector<Node> children;
    bool dropped = false;
  };
  std::map<std::pair<int, int>, int> paths;  // (parent path, curve point) -> path
  std::map<int, Expansion> expanded;          // path -> its expansion
  auto path_of = [&paths](int parent, int index) {
    return paths.emplace(std::make_pair(parent, index), static_cast<int>(paths.size())).first->second;
  };
  // one beam search per tier: its root layer holds one node per search of the tier (the base
  // frame turned by the roll; the node's mode is inherited by every junction after it), so the
  // rolls and modes compete for the same `beam` places at every junction
  Plan P;
  P.layers.resize(full + 1);
  auto Beam = [&](size_t tier, const std::vector<Search>& roots, bool separate) {
    P.layers[0].clear();
    for (const Search& s : roots) {
      Node root;
      root.root = static_cast<int>(P.layers[0].size());
      root.path = path_of(-1 - static_cast<int>(tier), root.root);
      root.propagate = seg->frames[0];
      root.propagate.R = root.propagate.R * AxisRotation(Eigen::Vector3d::UnitX(), s.roll);
      root.frame = jp.base_roll ? root.propagate : seg->frames[0];
      P.layers[0].push_back(root);
    }
    for (int j = 1; j <= full; ++j) {
      const bool last = j == full;
      const Chain& chain = seg->tasks[j - 1].chain;
      const int n = chain.joints();
      std::vector<int> ends;
      if (last) {
        // the tip: Eq. 1's end first, then back by at most Eq. 1's slack (epsilon per module)
        for (int s = 0; s == 0 || s * spacing <= tip_back + 1e-9; s += pts) ends.push_back(paper[j] - s);
      } else {
        for (int k = 0; k <= 2 * steps; ++k) {
          const int s = (k + 1) / 2 * (k % 2 ? 1 : -1);  // nearest Eq. 1's point first: 0, +1, -1, ...
          const int idx = paper[j] + s * pts;
          if (idx > 0 && idx < paper[j + 1] - 1) ends.push_back(idx);
        }
      }
      if (ends.empty()) ends.push_back(paper[j]);  // segments of a few points: Eq. 1's only
      const int far = *std::max_element(ends.begin(), ends.end());
      std::vector<Node>& parents = P.layers[j - 1];
      const int np = static_cast<int>(parents.size());
      // the parents expand independently (in parallel on the pool); merged in parent order
      std::vector<std::vector<Node>> children(np);
      std::vector<int> tests(np, 0);
      std::vector<char> dropped(np, 0);
      const FitParams fp = PlannerFit(params, n);
      std::vector<char> cached(np, 0);
      for (int pi = 0; pi < np; ++pi) {
        const auto e = expanded.find(parents[pi].path);
        if (e == expanded.end()) continue;
        cached[pi] = 1;
        children[pi] = e->second.children;
        for (Node& c : children[pi]) c.parent = pi;
        dropped[pi] = e->second.dropped;
      }
      pool->Run(np, [&](int worker, int pi) {
        const Node& p = parents[pi];
        if (cached[pi] || far <= p.index + 1) return;
        const bool free = roots[p.root].free;
        GridFitter& fitter = fitters[worker];
        WlnSolver wln(chain);
        ChainData data(chain);
        // one coarse fit per base serves every end candidate (the fit runs from the base)
        const Pose X_base = p.frame.Inverse();
        ModuleVector q_fit(n);
        fitter.Fit(chain, cs.curve, cs.Lo(p.index), cs.Hi(far), p.frame, fp, q_fit.data());
        int reached = 0;
        for (const int e : ends) {
          if (e <= p.index + 1) continue;
          // (the tip's candidates run from Eq. 1's end backwards and the tip is the farthest
          // reached: past a base's first reached end, its others can never be the tip)
          if ((jp.reached_per_base > 0 && reached >= jp.reached_per_base) || (last && reached > 0)) break;
          Node c;
          c.index = e;
          c.root = p.root;
          c.frame = c.propagate = NextFrame(curve, p.propagate, e);
          c.parent = pi;
          c.q = q_fit;
          c.fit = q_fit;
          // (free roll: the end's position and x axis only; the roll is whatever the module reaches)
          bool t = Reaches(wln, chain, X_base * c.frame, wp, jp.test_tol, q_fit, &c.q,
                           free ? TaskMode::kPositionAxis : TaskMode::kPose);
          ++tests[pi];
          if (t && free) {
            // the junction frame takes the reached roll (its x axis put exactly on the tangent),
            // and the module must meet that frame to its own tolerance: near the workspace's
            // edge (a nearly straight module) a frame reached to test_tol may not be (a curve of
            // 1000 had a module stall at 4e-6 rad), so a short pose solve from the tested
            // configuration confirms it
            ForwardKinematics(chain, p.frame, c.q.data(), &data);
            c.frame = c.propagate = NextFrame(curve, data.frames[n], e);
            t = wln.Solve(chain, X_base * c.frame, wp, q_fit.data(), c.q.data()).status == SolveStatus::kConverged;
          }
          if (!t) continue;
          ++reached;
          // (on the segment up to this end, as the guided plan's cost)
          c.cost = p.cost + ShapeCost(chain, p.frame, cs.curve, cs.Lo(p.index), cs.Hi(e), c.q.data(), &data);
          if (c.cost >= bound) {
            dropped[pi] = 1;
            continue;
          }
          children[pi].push_back(std::move(c));
        }
      });
      std::vector<Node> layer;
      for (int pi = 0; pi < np; ++pi) {
        if (!cached[pi]) {
          for (Node& c : children[pi]) c.path = path_of(parents[pi].path, c.index);
          expanded[parents[pi].path] = {children[pi], dropped[pi] != 0};
        }
        P.tests += tests[pi];
        dropped_any = dropped_any || dropped[pi];
        for (Node& c : children[pi]) {
          // one node per curve point (per search, when separate): the best way there
          auto same = std::find_if(layer.begin(), layer.end(), [&](const Node& x) {
            return x.index == c.index && (!separate || x.root == c.root);
          });
          if (same == layer.end()) layer.push_back(std::move(c));
          else if (Better(c, *same)) *same = std::move(c);
        }
      }
      std::stable_sort(layer.begin(), layer.end(), last ? TipBetter : Better);
      // keep the `beam` best (of each search, when separate)
      std::vector<int> kept(roots.size(), 0);
      std::vector<Node> next;
      for (Node& c : layer) {
        int& k = kept[separate ? c.root : 0];
        if (k < beam) {
          ++k;
          next.push_back(std::move(c));
        }
      }
      P.layers[j] = std::move(next);
    }
  };
  // tier 0 first as one search (its searches share the beam), then, if that reaches no plan,
  // as separate searches (a beam each: more candidates survive), then the later tiers
  std::vector<std::pair<size_t, bool>> order;
  for (size_t t = 0; t < tiers.size(); ++t) {
    if (t == 0 && tiers[t].size() > 1) order.push_back({t, false});
    order.push_back({t, true});
  }
  const Node* tip = nullptr;
  const Search* tip_search = nullptr;  // the tip's root: roll and mode
  int deepest = 0;  // the deepest junction any pass reached
  for (const auto& [t, separate] : order) {
    if (tiers[t].empty()) continue;
    Beam(t, tiers[t], separate);
    plan.escalated = plan.escalated || t == 2;
    for (int j = full; j > deepest; --j)
      if (!P.layers[j].empty()) {
        deepest = j;
        break;
      }
    if (!P.layers[full].empty()) {
      tip = &P.layers[full][0];
      tip_search = &tiers[t][tip->root];
      break;
    }
    if (dropped_any) break;  // what it dropped cost more than the guided plan, which stands
  }
  plan.tests += P.tests;
  plan.guided = false;
  if (guided_fallback >= 0) {
    // the guided plan reached every module: it stands unless the beam search found a plan
    // reaching as far with a lower tested shape cost
    const Guided& g = gs[guided_fallback];
    if (!tip || tip->index < g.end_index[full - 1] ||
        (tip->index == g.end_index[full - 1] && g.test_cost <= tip->cost)) {
      apply_guided(g);
      return plan;
    }
  }
  if (!tip) {
    // no plan reaches every module: Eq. 1's junctions and the downstream repair do better
    // (measured on the universal-joint robot), so keep them and say from which module on no
    // candidate was reached
    plan.unreached = full - deepest;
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
    if (SeedModules(params)) seg->tasks[j - 1].q_fit_seed = c.fit;
    node = c.parent;
  }
  frames[0] = P.layers[0][node].frame;
  plan.planned = true;
  plan.roll = tip_search->roll;
  plan.free_roll = tip_search->free;
  plan.unreached = 0;
  plan.test_shape_cost = tip->cost;
  for (int j = 1; j < full; ++j) plan.shifts.push_back(curve.arc(end_index[j - 1]) - curve.arc(paper[j]));
  plan.tip_shift = curve.arc(end_index[full - 1]) - curve.arc(paper[full]);
  SetJunctions(curve, end_index, frames, seg);
  plan.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return plan;
}

}  // namespace hf
