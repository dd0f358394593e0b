#include "hyperfit/scheme/module/fit.h"

#include <algorithm>
#include <limits>

namespace hyperfit {

namespace {

// squared distance from p to bracket segment i (the paper's objective term)
inline double SegmentDist2(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& d,
                           double len2) {
  const Eigen::Vector3d w = p - a;
  const double t = std::clamp(w.dot(d) / len2, 0.0, 1.0);
  return (w - t * d).squaredNorm();
}

}  // namespace

void GridFitter::Chunks() {
  const int segs = static_cast<int>(seg_dir_.size());
  const int nc = (segs + kChunk - 1) / kChunk;
  chunk_center_.resize(nc);
  chunk_radius_.resize(nc);
  chunk_d2_.resize(nc);
  for (int c = 0; c < nc; ++c) {
    const int a = c * kChunk, b = std::min(segs, a + kChunk);  // points a..b
    // the ball holds the chunk's segments (the convex hull of its points)
    chunk_radius_[c] = BoundingBall(&bracket_[a], b - a + 1, &chunk_center_[c]);
  }
  chunk_radius_max_ = nc > 0 ? *std::max_element(chunk_radius_.begin(), chunk_radius_.end()) : 0.0;
}

double GridFitter::Dist2(const Eigen::Vector3d& p, double bound) {
  // exact minimum over the bracket's segments, visiting the chunk with the nearest centre
  // first and skipping every chunk whose ball is farther than min(best so far, bound)
  double best = (p - bracket_[0]).squaredNorm();
  const int segs = static_cast<int>(seg_dir_.size());
  const int nc = static_cast<int>(chunk_center_.size());
  int first = 0;
  double dmin = std::numeric_limits<double>::infinity();
  for (int c = 0; c < nc; ++c) {
    const double d2 = (p - chunk_center_[c]).squaredNorm();
    chunk_d2_[c] = d2;
    if (d2 < dmin) {
      dmin = d2;
      first = c;
    }
  }
  bound_tests_ += nc;
  // every point of the bracket is at least sqrt(dmin) - (largest radius) away: a candidate
  // that cannot beat the bound is rejected without scanning a segment
  if (nc > 0 && bound < std::numeric_limits<double>::infinity()) {
    const double lb = std::sqrt(dmin) - chunk_radius_max_;
    if (lb > 0 && lb * lb >= bound * (1 + 1e-10)) return std::numeric_limits<double>::infinity();
  }
  auto scan = [&](int c) {
    const int a = c * kChunk, b = std::min(segs, a + kChunk);
    for (int i = a; i < b; ++i) best = std::min(best, SegmentDist2(p, bracket_[i], seg_dir_[i], seg_len2_[i]));
    distance_tests_ += b - a;
  };
  if (nc > 0) scan(first);
  double reach = std::sqrt(std::min(best, bound));
  for (int c = 0; c < nc; ++c) {
    if (c == first) continue;
    const double r = chunk_radius_[c] + reach;
    if (chunk_d2_[c] >= r * r * (1 + 1e-10)) continue;  // no point of the chunk is that near
    const double before = best;
    scan(c);
    if (best < before) reach = std::sqrt(std::min(best, bound));
  }
  return best < bound ? best : std::numeric_limits<double>::infinity();
}

double GridFitter::Search(int depth, const Eigen::Matrix3d& R, const Eigen::Vector3d& p, double partial) {
  const std::vector<Candidate>& cands = *table_[depth];
  const bool last = depth + 1 == depth_;
  for (int c = 0; c < static_cast<int>(cands.size()); ++c) {
    const Eigen::Vector3d pc = p + R * cands[c].p;
    ++evaluations_;
    // a candidate whose distance makes partial + d2 >= best_ is pruned: Dist2 may stop early
    // (the margin keeps the decision identical to comparing the exact sum)
    const double bound = prune_ && best_ < std::numeric_limits<double>::infinity()
                             ? (best_ - partial) + 1e-12 * best_
                             : std::numeric_limits<double>::infinity();
    const double cost = partial + Dist2(pc, bound);
    if (prune_ && cost >= best_) continue;  // costs only grow deeper: exact pruning
    choice_[depth] = c;
    if (last) {
      if (cost < best_) {
        best_ = cost;
        std::copy(choice_, choice_ + depth_, best_choice_);
      }
    } else {
      Search(depth + 1, R * cands[c].R, pc, cost);
    }
  }
  return best_;
}

int GridFitter::TableIndex(const Chain& chain, int j, const FitParams& params) {
  const double lo = std::max(params.q_min, chain.lower(j)), hi = std::min(params.q_max, chain.upper(j));
  const Pose& L = chain.link(j);
  for (size_t i = 0; i < tables_.size(); ++i) {
    const Table& t = tables_[i];
    if (t.axis == chain.axis(j) && t.link.R == L.R && t.link.p == L.p && t.lo == lo && t.hi == hi && t.step == params.step)
      return static_cast<int>(i);
  }
  Table t{chain.axis(j), L, lo, hi, params.step, {}};
  const int steps = static_cast<int>(std::floor((hi - lo) / params.step + 1e-9));
  for (int s = 0; s <= steps; ++s) {
    const double v = lo + s * params.step;
    const Eigen::Matrix3d Rj = AxisRotation(chain.axis(j), v);
    t.candidates.push_back(Candidate{Rj * L.R, Rj * L.p, v});
  }
  if (t.candidates.empty()) t.candidates.push_back(Candidate{L.R, L.p, 0.0});
  tables_.push_back(std::move(t));
  return static_cast<int>(tables_.size()) - 1;
}

double GridFitter::WindowCost(const Eigen::Matrix3d& R0, const Eigen::Vector3d& p0, const int* choice) {
  Eigen::Matrix3d R = R0;
  Eigen::Vector3d p = p0;
  double cost = 0;
  for (int d = 0; d < depth_; ++d) {
    const Candidate& c = (*table_[d])[choice[d]];
    p = p + R * c.p;
    ++evaluations_;
    cost += Dist2(p, std::numeric_limits<double>::infinity());
    R = R * c.R;
  }
  return cost;
}

double GridFitter::GreedyCost(const Eigen::Matrix3d& R0, const Eigen::Vector3d& p0, int* choice) {
  Eigen::Matrix3d R = R0;
  Eigen::Vector3d p = p0;
  double cost = 0;
  for (int d = 0; d < depth_; ++d) {
    const std::vector<Candidate>& cands = *table_[d];
    double best = std::numeric_limits<double>::infinity();
    for (int c = 0; c < static_cast<int>(cands.size()); ++c) {
      ++evaluations_;
      const double d2 = Dist2(p + R * cands[c].p, best);
      if (d2 < best) {
        best = d2;
        choice[d] = c;
      }
    }
    const Candidate& c = cands[choice[d]];
    p = p + R * c.p;
    R = R * c.R;
    cost += best;
  }
  return cost;
}

double GridFitter::WindowTables(const Chain& chain, const FitParams& params, int i, int kk) {
  // grid candidates per window joint: A = Rot(u, v) * L for each grid value v
  // (indices first: adding a table may move the others; a workspace, not a registry, so a
  // fitter that has seen many different joints starts over)
  double l_k = 0.0;
  if (tables_.size() + kk > kMaxTables) tables_.clear();
  int index[kMaxModuleJoints];
  for (int d = 0; d < kk; ++d) {
    l_k += chain.link_length(i + d);
    index[d] = TableIndex(chain, i + d, params);
  }
  for (int d = 0; d < kk; ++d) table_[d] = &tables_[index[d]].candidates;
  return l_k;
}

int GridFitter::Bracket(const Backbone& curve, const Eigen::Vector3d& p, double l_k, int start, int last) {
  // bracketing (Eq. 2): from the point nearest the window base until arc >= l_k
  const NearestPoint np = curve.Nearest(p, start, last);
  start = np.segment;
  const double s_end = np.arc + l_k;
  int end = std::min(last, curve.IndexAtArc(s_end) + 1);
  end = std::max(end, std::min(start + 1, last));
  bracket_.assign(curve.points().begin() + start, curve.points().begin() + end + 1);
  seg_dir_.resize(bracket_.size() - 1);
  seg_len2_.resize(bracket_.size() - 1);
  for (size_t s = 0; s + 1 < bracket_.size(); ++s) {
    seg_dir_[s] = bracket_[s + 1] - bracket_[s];
    seg_len2_[s] = std::max(seg_dir_[s].squaredNorm(), 1e-300);
  }
  Chunks();
  return start;
}

void GridFitter::Incumbent(const Chain& chain, const FitParams& params, int i, int kk, const double* q, const Pose& F) {
  // an incumbent before the search, a hair above its cost: branch-and-bound prunes from the
  // first node, and the search still returns the first candidate (in its order) of the least
  // cost, as from an infinite bound. The incumbent: each joint at the angle of the previous
  // joint about the same axis, snapped to the grid (a smooth curve bends evenly). Measured:
  // the paper's 2-D curve 1416 instead of 5568 evaluations, every fit identical
  for (int d = 0; d < kk; ++d) {
    const int j = i + d;
    double v = 0;  // no such joint yet: straight
    for (int b = j - 1; b >= 0; --b)
      if (chain.axis(b).dot(chain.axis(j)) > 1 - 1e-9) {
        v = b < i ? q[b] : (*table_[b - i])[best_choice_[b - i]].value;
        break;
      }
    const std::vector<Candidate>& t = *table_[d];
    const int s = static_cast<int>(std::lround((v - t.front().value) / params.step));
    best_choice_[d] = std::clamp(s, 0, static_cast<int>(t.size()) - 1);
  }
  double c = WindowCost(F.R, F.p, best_choice_);
  // ... or, when it costs less, each joint in turn at the value that puts its link end
  // nearest the curve (the pose a tight bend needs, where the first one overshoots it;
  // measured on the 3-D paper curve's last module: half the evaluations). One joint: that
  // is the search itself
  int greedy[kMaxModuleJoints];
  const double g = kk > 1 ? GreedyCost(F.R, F.p, greedy) : std::numeric_limits<double>::infinity();
  if (g < c) {
    c = g;
    std::copy(greedy, greedy + kk, best_choice_);
  }
  best_ = c + 1e-9 * std::max(c, 1e-12);
}

FitStats GridFitter::Fit(const Chain& chain, const Backbone& curve, int first, int last, const Pose& base,
                         const FitParams& params, double* q, int joints_to_fit) {
  const int n = chain.joints();
  if (joints_to_fit < 0 || joints_to_fit > n) joints_to_fit = n;
  std::fill(q, q + n, 0.0);
  FitStats stats;
  const int k = std::max(1, std::min(params.k, kMaxModuleJoints));
  const int commit = params.commit > 0 ? std::min(params.commit, k) : k;
  prune_ = params.prune;

  last = std::clamp(last, 0, curve.size() - 1);
  Pose F = base;                           // frame before the window's first joint
  int start = std::clamp(first, 0, last);  // first curve point the bracket may use (forward only)
  int i = 0;
  while (i < joints_to_fit) {
    const int kk = std::min(k, joints_to_fit - i);
    const double l_k = WindowTables(chain, params, i, kk);
    start = Bracket(curve, F.p, l_k, start, last);
    // grid search (Eq. 3), depth first with pruning
    depth_ = kk;
    best_ = std::numeric_limits<double>::infinity();
    evaluations_ = distance_tests_ = bound_tests_ = 0;
    std::fill(best_choice_, best_choice_ + kk, 0);
    if (prune_) Incumbent(chain, params, i, kk, q, F);
    Search(0, F.R, F.p, 0.0);
    stats.evaluations += evaluations_;
    stats.distance_tests += distance_tests_;
    stats.bound_tests += bound_tests_;
    stats.cost += best_;
    ++stats.windows;
    // commit the first joints of the window (all of them in the last window)
    const int keep = (i + kk >= joints_to_fit) ? kk : std::min(commit, kk);
    for (int d = 0; d < keep; ++d) {
      const Candidate& c = (*table_[d])[best_choice_[d]];
      q[i + d] = c.value;
      F = F * Pose{c.R, c.p};
    }
    i += keep;
  }
  stats.end = F;
  stats.next = start;
  return stats;
}

}  // namespace hyperfit
