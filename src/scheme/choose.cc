#include "hyperfit/scheme/choose.h"

#include <algorithm>
#include <cmath>

namespace hyperfit {
namespace {

// Junction candidates move along the curve in steps of this many mean links (0.15 on the
// paper's robot, three times Eq. 1's epsilon) ...
constexpr double kShiftLinks = 0.1;
// ... on up to this many steps each side of Eq. 1's point when its rolls reach no path (the
// shifts that were needed on 1000 random curves stay within 0.3).
constexpr int kMaxWiden = 2;

}  // namespace

std::vector<LayerSpec> FirstCandidates(const Segmentation& seg, int rolls, const std::vector<int>& widen, int step,
                                       bool base_roll, bool full_turn) {
  std::vector<LayerSpec> spec(seg.full + 1);
  const int base_rolls = base_roll ? (2 * widen[0] + 1) * rolls : 1;
  spec[0].points = {0};
  for (int r = 0; r < base_rolls; ++r) spec[0].rolls.push_back(M_PI * r / base_rolls);
  for (int j = 1; j <= seg.full; ++j) {
    const bool tip = j == seg.full && !seg.partial;
    const int eq1 = seg.end_index[j - 1];
    const int positions = 2 * widen[j] + 1;
    // Eq. 1's point first, then alternately after and before it (the tip: back only, in a
    // quarter of the step, as Eq. 1's slack is short)
    const int tip_step = std::max(1, step / 4);
    for (int k = 0; k < positions; ++k)
      spec[j].points.push_back(tip ? eq1 - k * tip_step : eq1 + (k + 1) / 2 * (k % 2 ? step : -step));
    const double span = full_turn ? 2 * M_PI : M_PI;
    for (int r = 0; r < rolls; ++r) spec[j].rolls.push_back(span * r / rolls);
  }
  return spec;
}

std::vector<LayerSpec> CandidatesAround(const Backbone& curve, const Segmentation& seg, const Layers& layers,
                                        const std::vector<Survey>& surveys, const Choice& choice, int shifts, int step,
                                        double roll_step, bool base_roll) {
  std::vector<LayerSpec> spec(seg.full + 1);
  const int positions = 2 * shifts + 1;
  const EndFrame& base = layers[0][choice.node[0]];
  const double base_roll0 = RollOf(curve, seg, 0, base);
  spec[0].points = {0};
  spec[0].rolls.push_back(base_roll0);
  if (base_roll)
    for (int k = 1; k < positions; ++k) spec[0].rolls.push_back(base_roll0 + (k + 1) / 2 * (k % 2 ? roll_step : -roll_step));
  for (int j = 1; j <= seg.full; ++j) {
    const bool tip = j == seg.full && !seg.partial;
    // the roll the module before reached on the path (its candidate's when the roll is fixed)
    EndFrame e = layers[j][choice.node[j]];
    e.frame.R = surveys[j - 1].edges[choice.edge[j - 1]].reached.R;
    const double roll = RollOf(curve, seg, j, e);
    if (step > 0) {
      for (int k = 0; k < positions; ++k)
        spec[j].points.push_back(tip ? e.index - k * step : e.index + (k + 1) / 2 * (k % 2 ? step : -step));
      spec[j].rolls = {roll};
    } else {
      spec[j].points = {e.index};
      for (int k = 0; k < positions; ++k) spec[j].rolls.push_back(roll + (k + 1) / 2 * (k % 2 ? roll_step : -roll_step));
    }
  }
  return spec;
}

namespace {

// the k cheapest paths from the base to each candidate: labels (cost, last edge, its label at
// the edge's start), cheapest first, per layer and candidate
struct Label {
  double cost;
  int edge, parent;
};
using Labels = std::vector<std::vector<std::vector<Label>>>;

// a path's last node: (partial module edge or -1, node, label) and its cost
struct End {
  int partial_edge, node, label;
  double cost;
};

// the labels layer by layer, as deep as any path reaches (`*deepest`: that layer)
Labels CheapestLabels(const Layers& layers, const std::vector<Survey>& surveys, int k, int* deepest) {
  const int full = static_cast<int>(layers.size()) - 1;
  Labels labels(full + 1);
  for (int j = 0; j <= full; ++j) labels[j].resize(layers[j].size());
  for (auto& l : labels[0]) l.push_back({0.0, -1, -1});
  auto insert = [k](std::vector<Label>* v, Label x) {
    // (ties keep the earlier: Eq. 1's candidates and edges come first)
    auto it = std::upper_bound(v->begin(), v->end(), x, [](const Label& a, const Label& b) { return a.cost < b.cost; });
    if (it - v->begin() >= k) return;
    v->insert(it, x);
    if (static_cast<int>(v->size()) > k) v->pop_back();
  };
  *deepest = 0;
  for (int j = 0; j < full; ++j) {
    const std::vector<Edge>& edges = surveys[j].edges;
    for (int e = 0; e < static_cast<int>(edges.size()); ++e) {
      const std::vector<Label>& from = labels[j][edges[e].start];
      for (int l = 0; l < static_cast<int>(from.size()); ++l)
        insert(&labels[j + 1][edges[e].end], {from[l].cost + edges[e].cost, e, l});
    }
    bool any = false;
    for (const auto& l : labels[j + 1]) any = any || !l.empty();
    if (!any) break;
    *deepest = j + 1;
  }
  return labels;
}

// the paths' last nodes, best first: a partial module's edges from the last layer, else the
// tip as far along the curve as any path reaches, then the cheapest
std::vector<End> PathEnds(const Layers& layers, const std::vector<Survey>& surveys, const Labels& labels, bool partial) {
  const int full = static_cast<int>(layers.size()) - 1;
  std::vector<End> ends;
  if (partial) {
    const std::vector<Edge>& edges = surveys[full].edges;
    for (int e = 0; e < static_cast<int>(edges.size()); ++e) {
      const std::vector<Label>& from = labels[full][edges[e].start];
      for (int l = 0; l < static_cast<int>(from.size()); ++l) ends.push_back({e, edges[e].start, l, from[l].cost + edges[e].cost});
    }
    std::stable_sort(ends.begin(), ends.end(), [](const End& a, const End& b) { return a.cost < b.cost; });
    return ends;
  }
  for (int a = 0; a < static_cast<int>(layers[full].size()); ++a)
    for (int l = 0; l < static_cast<int>(labels[full][a].size()); ++l) ends.push_back({-1, a, l, labels[full][a][l].cost});
  std::stable_sort(ends.begin(), ends.end(), [&](const End& a, const End& b) {
    const int ia = layers[full][a.node].index, ib = layers[full][b.node].index;
    return ia != ib ? ia > ib : a.cost < b.cost;
  });
  if (!ends.empty()) {
    const int tip = layers[full][ends[0].node].index;
    ends.erase(std::remove_if(ends.begin(), ends.end(), [&](const End& x) { return layers[full][x.node].index != tip; }),
               ends.end());
  }
  return ends;
}

// the path that ends at `end`, followed back through the labels
Choice PathTo(const End& end, const std::vector<Survey>& surveys, const Labels& labels, bool partial) {
  const int full = static_cast<int>(labels.size()) - 1;
  Choice c;
  c.complete = true;
  c.cost = end.cost;
  c.node.assign(full + 1, 0);
  c.edge.assign(full + (partial ? 1 : 0), -1);
  if (partial) c.edge[full] = end.partial_edge;
  c.node[full] = end.node;
  int l = end.label;
  for (int j = full; j > 0; --j) {
    const Label& x = labels[j][c.node[j]][l];
    c.edge[j - 1] = x.edge;
    c.node[j - 1] = surveys[j - 1].edges[x.edge].start;
    l = x.parent;
  }
  return c;
}

}  // namespace

std::vector<Choice> ChooseJunctions(const Layers& layers, const std::vector<Survey>& surveys, bool partial, int k) {
  int deepest = 0;
  const Labels labels = CheapestLabels(layers, surveys, k, &deepest);
  const std::vector<End> ends = PathEnds(layers, surveys, labels, partial);
  std::vector<Choice> out;
  for (int i = 0; i < static_cast<int>(ends.size()) && i < k; ++i) {
    out.push_back(PathTo(ends[i], surveys, labels, partial));
    out.back().deepest = deepest;
  }
  if (out.empty()) {
    Choice c;
    c.deepest = deepest;
    out.push_back(c);
  }
  return out;
}

Choice ChooseJunctions(const Layers& layers, const std::vector<Survey>& surveys, bool partial) {
  return ChooseJunctions(layers, surveys, partial, 1)[0];
}

int ShiftStep(const Chain& chain, const Backbone& curve) {
  const double spacing = curve.size() > 1 ? curve.arc(1) - curve.arc(0) : 1.0;
  return std::max(1, static_cast<int>(std::lround(kShiftLinks * chain.length() / chain.joints() / spacing)));
}

FirstRounds::FirstRounds(const Segmentation& seg, int rolls, int step, bool base_roll, bool full_turn)
    : seg_(seg), first_rolls_(rolls), rolls_(rolls), step_(step), base_roll_(base_roll), full_turn_(full_turn),
      widen_(seg.full + 1, 0) {}

std::vector<LayerSpec> FirstRounds::Candidates() const {
  if (!halved_) return FirstCandidates(seg_, rolls_, widen_, step_, base_roll_, full_turn_);
  // a nearly straight segment leaves its module no room to bend: its junctions must move back
  // by less than a step, and the ones after it with them
  std::vector<int> twice(seg_.full + 1, 2 * kMaxWiden);
  twice[0] = widen_[0];
  return FirstCandidates(seg_, rolls_, twice, std::max(1, step_ / 2), base_roll_, full_turn_);
}

bool FirstRounds::Escalate(int deepest, bool* reuse) {
  bool wider = false;  // module `deepest` joins layer deepest to layer deepest + 1
  for (int j : {deepest, deepest + 1})
    if (j <= seg_.full && widen_[j] < kMaxWiden) {
      ++widen_[j];
      wider = true;
    }
  if (!wider) {
    if (halved_) return false;
    if (rolls_ > first_rolls_) {
      halved_ = true;
      rolls_ = first_rolls_;
    } else {
      rolls_ *= 2;
    }
  }
  *reuse = wider && !halved_;
  return true;
}

bool FartherOrCheaper(const SurveyedPath& q, const SurveyedPath& p) {
  const int tip = p.layers.back()[p.choice.node.back()].index;
  const int tip_q = q.choice.complete ? q.layers.back()[q.choice.node.back()].index : -1;
  return tip_q > tip || (tip_q == tip && q.choice.cost < p.choice.cost);
}

std::vector<ModuleTask> NarrowedTasks(const std::vector<SurveyedPath>& paths, const Segmentation& seg) {
  const int m = static_cast<int>(seg.kinds.size());
  std::vector<ModuleTask> solve;
  for (const SurveyedPath& p : paths)
    for (int j = 0; j < m; ++j) {
      if (j >= seg.controlled()) {
        solve.push_back(p.tasks[j]);
        continue;
      }
      const int a = p.choice.node[j];
      const int b = j < seg.full ? p.choice.node[j + 1] : -1;
      ModuleVector q_fit, q_seed;
      if (!p.surveys.empty()) {
        q_fit = p.surveys[j].fits[a];
        q_seed = p.surveys[j].edges[p.choice.edge[j]].q;
      }
      solve.push_back(Narrow(p.tasks[j], a, b, q_fit, q_seed));
    }
  return solve;
}

}  // namespace hyperfit
