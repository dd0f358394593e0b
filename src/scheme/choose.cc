#include "scheme/choose.h"

#include <cmath>

namespace hf {

std::vector<LayerSpec> FirstCandidates(const Segmentation& seg, int rolls, const std::vector<int>& widen, int step,
                                       bool base_roll) {
  std::vector<LayerSpec> spec(seg.full + 1);
  const int base_rolls = base_roll ? (2 * widen[0] + 1) * rolls : 1;
  spec[0].points = {0};
  for (int r = 0; r < base_rolls; ++r) spec[0].rolls.push_back(M_PI * r / base_rolls);
  for (int j = 1; j <= seg.full; ++j) {
    const bool tip = j == seg.full && !seg.partial;
    const int eq1 = seg.end_index[j - 1];
    const int positions = 2 * widen[j] + 1;
    // Eq. 1's point first, then alternately after and before it (the tip: back only)
    for (int k = 0; k < positions; ++k)
      spec[j].points.push_back(tip ? eq1 - k * step : eq1 + (k + 1) / 2 * (k % 2 ? step : -step));
    for (int r = 0; r < rolls; ++r) spec[j].rolls.push_back(M_PI * r / rolls);
  }
  return spec;
}

std::vector<LayerSpec> CandidatesAround(const Backbone& curve, const Segmentation& seg, const Layers& layers,
                                        const Choice& choice, int shifts, int step, double roll_step,
                                        bool base_roll) {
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
    const EndFrame& e = layers[j][choice.node[j]];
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

Choice ChooseJunctions(const Layers& layers, const std::vector<Survey>& surveys, bool partial) {
  const int full = static_cast<int>(layers.size()) - 1;
  Choice c;
  // cost[j][a]: the cheapest path from the base to candidate a of layer j; via[j][a]: its last edge
  std::vector<std::vector<double>> cost(full + 1);
  std::vector<std::vector<int>> via(full + 1);
  for (int j = 0; j <= full; ++j) {
    cost[j].assign(layers[j].size(), INFINITY);
    via[j].assign(layers[j].size(), -1);
  }
  for (double& x : cost[0]) x = 0;
  for (int j = 0; j < full; ++j) {
    const std::vector<Edge>& edges = surveys[j].edges;
    for (int e = 0; e < static_cast<int>(edges.size()); ++e) {
      const Edge& ed = edges[e];
      const double x = cost[j][ed.start] + ed.cost;
      if (x < cost[j + 1][ed.end]) {
        cost[j + 1][ed.end] = x;
        via[j + 1][ed.end] = e;
      }
    }
    bool any = false;
    for (double x : cost[j + 1]) any = any || std::isfinite(x);
    if (!any) break;
    c.deepest = j + 1;
  }
  // the path's last node
  int last = -1;
  int partial_edge = -1;
  double best = INFINITY;
  if (partial) {
    // the partial module's fit from each reached start
    const std::vector<Edge>& edges = surveys[full].edges;
    for (int e = 0; e < static_cast<int>(edges.size()); ++e) {
      const double x = cost[full][edges[e].start] + edges[e].cost;
      if (x < best) {
        best = x;
        last = edges[e].start;
        partial_edge = e;
      }
    }
  } else {
    for (int a = 0; a < static_cast<int>(layers[full].size()); ++a) {
      if (!std::isfinite(cost[full][a])) continue;
      const bool farther = last >= 0 && layers[full][a].index > layers[full][last].index;
      const bool same = last >= 0 && layers[full][a].index == layers[full][last].index;
      if (last < 0 || farther || (same && cost[full][a] < best)) {
        last = a;
        best = cost[full][a];
      }
    }
  }
  if (last < 0) return c;
  c.complete = true;
  c.cost = best;
  c.node.assign(full + 1, 0);
  c.edge.assign(full + (partial ? 1 : 0), -1);
  if (partial) c.edge[full] = partial_edge;
  c.node[full] = last;
  for (int j = full; j > 0; --j) {
    const int e = via[j][c.node[j]];
    c.edge[j - 1] = e;
    c.node[j - 1] = surveys[j - 1].edges[e].start;
  }
  return c;
}

}  // namespace hf
