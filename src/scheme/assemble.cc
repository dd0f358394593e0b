#include "hyperfit/scheme/assemble.h"

#include <algorithm>
#include <cmath>

namespace hyperfit {

void Assemble(const std::vector<ModuleReport>& modules, std::vector<double>* q) {
  for (const ModuleReport& m : modules)
    for (int i = 0; i < m.solution.q.size(); ++i) (*q)[m.first_joint + i] = m.solution.q(i);
}

Pose ReachedBase(const Chain& chain, const Pose& X_WB, const std::vector<double>& q, int first_joint) {
  ChainData data(chain);
  ForwardKinematics(chain, X_WB, q.data(), &data);
  return data.frames[first_joint];
}

bool MeasureJunctions(const Chain& chain, const Pose& X_WB, const std::vector<double>& q, const Backbone& curve,
                      const std::vector<EndFrame>& junctions, bool free_roll, std::vector<ModuleReport>* modules,
                      double* tip_error, double* tip_angle_error) {
  ChainData data(chain);
  ForwardKinematics(chain, X_WB, q.data(), &data);
  bool met = true;
  int last_full = -1;
  for (size_t j = 0; j < modules->size(); ++j) {
    ModuleReport& mr = (*modules)[j];
    if (mr.kind != ModuleKind::kFull) continue;
    const Pose& E = data.frames[mr.first_joint + mr.solution.q.size()];
    const EndFrame& target = junctions[j + 1];
    mr.junction_pos_error = (E.p - target.frame.p).norm();
    mr.junction_rot_error = free_roll ? std::acos(std::clamp(E.R.col(0).dot(target.frame.R.col(0)), -1.0, 1.0))
                                      : RotationAngle(E.R, target.frame.R);
    mr.junction_curve_distance = curve.Nearest(E.p, junctions[j].index, target.index).distance;
    if (mr.junction_pos_error > 1e-6 || mr.junction_rot_error > 1e-6) met = false;
    last_full = static_cast<int>(j);
  }
  if (last_full < 0) return false;
  const ModuleReport& mr = (*modules)[last_full];
  const Pose& E = data.frames[mr.first_joint + mr.solution.q.size()];
  const int idx = junctions[last_full + 1].index;
  *tip_error = (E.p - curve.point(idx)).norm();
  *tip_angle_error = std::acos(std::clamp(E.R.col(0).dot(curve.tangent(idx)), -1.0, 1.0));
  return met;
}

ShapeMetrics MeasureShape(const Chain& chain, const Pose& X_WB, const double* q, const Backbone& curve, double covered,
                          int links, bool frechet) {
  ShapeMetrics s;
  ChainData data(chain);
  ForwardKinematics(chain, X_WB, q, &data);
  const int last = std::min(curve.size() - 1, curve.IndexAtArc(covered + 1e-12));
  double sum2 = 0, sum = 0;
  std::vector<Eigen::Vector3d> robot{data.frames[0].p};
  for (int c = 0; c < links; ++c) {
    const double d = curve.Nearest(data.frames[c + 1].p, 0, std::max(last, 1)).distance;
    sum2 += d * d;
    sum += d;
    s.max = std::max(s.max, d);
    robot.push_back(data.frames[c + 1].p);
  }
  s.points = links;
  if (links > 0) {
    s.rms = std::sqrt(sum2 / links);
    s.mean = sum / links;
  }
  if (links > 0 && frechet) {
    // both polylines sampled at about 0.1 link length, so the discrete distance approaches the
    // continuous Fréchet distance
    const double h = 0.1 * chain.length() / std::max(1, chain.joints()) + 1e-9;  // mean link (some are 0 long)
    std::vector<Eigen::Vector3d> dense{robot[0]}, target;
    for (size_t i = 1; i < robot.size(); ++i) {
      const int pieces = std::max(1, static_cast<int>(std::ceil((robot[i] - robot[i - 1]).norm() / h)));
      for (int k = 1; k <= pieces; ++k) dense.push_back(robot[i - 1] + (robot[i] - robot[i - 1]) * (double(k) / pieces));
    }
    const double covered_len = curve.arc(std::max(last, 1));
    const int pieces = std::max(1, static_cast<int>(std::ceil(covered_len / h)));
    for (int k = 0; k <= pieces; ++k) target.push_back(curve.PointAt(covered_len * k / pieces));
    s.frechet = DiscreteFrechet(dense, target);
  }
  return s;
}

double DiscreteFrechet(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  if (a.empty() || b.empty()) return 0.0;
  const size_t nb = b.size();
  std::vector<double> prev(nb), cur(nb);
  for (size_t i = 0; i < a.size(); ++i) {
    for (size_t j = 0; j < nb; ++j) {
      const double d = (a[i] - b[j]).norm();
      if (i == 0 && j == 0) cur[j] = d;
      else if (i == 0) cur[j] = std::max(cur[j - 1], d);
      else if (j == 0) cur[j] = std::max(prev[0], d);
      else cur[j] = std::max(std::min({prev[j], prev[j - 1], cur[j - 1]}), d);
    }
    std::swap(prev, cur);
  }
  return prev[nb - 1];
}

}  // namespace hyperfit
