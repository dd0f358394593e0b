#include "hyperfit/curve/robot_made.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hyperfit {
namespace {

constexpr int kDenseSpan = 256;  // evaluations per span to find its arc length (a span is a
                                 // gentle cubic: chord sums converge to ~1e-6 of its length)

// one cubic Hermite span from a to b with end velocities ma, mb (per unit span parameter)
struct HermiteSpan {
  Eigen::Vector3d a, b, ma, mb;
  Eigen::Vector3d Point(double s) const {
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * a + (s3 - 2 * s2 + s) * ma + (-2 * s3 + 3 * s2) * b + (s3 - s2) * mb;
  }
  Eigen::Vector3d Velocity(double s) const {
    const double s2 = s * s;
    return (6 * s2 - 6 * s) * a + (3 * s2 - 4 * s + 1) * ma + (-6 * s2 + 6 * s) * b + (3 * s2 - 2 * s) * mb;
  }
};

// the spans of the spline: knot intervals d_i = |P_{i+1} - P_i|^alpha, Catmull-Rom velocities
// at the interior knots, the given start direction and the last chord at the ends
std::vector<HermiteSpan> Spans(const std::vector<Eigen::Vector3d>& P, const Eigen::Vector3d& start_dir, double alpha) {
  const size_t n = P.size() - 1;
  std::vector<double> d(n);
  for (size_t i = 0; i < n; ++i) d[i] = std::pow((P[i + 1] - P[i]).norm(), alpha);
  std::vector<Eigen::Vector3d> v(n + 1);  // velocity per unit knot parameter
  v[0] = start_dir * (P[1] - P[0]).norm() / d[0];
  v[n] = (P[n] - P[n - 1]) / d[n - 1];
  for (size_t i = 1; i < n; ++i)
    v[i] = (P[i] - P[i - 1]) / d[i - 1] - (P[i + 1] - P[i - 1]) / (d[i - 1] + d[i]) + (P[i + 1] - P[i]) / d[i];
  std::vector<HermiteSpan> spans(n);
  for (size_t i = 0; i < n; ++i) spans[i] = {P[i], P[i + 1], v[i] * d[i], v[i + 1] * d[i]};
  return spans;
}

// the span's parameters at uniform arc-length spacing of at most `spacing`, from 0 (included)
// to 1 (excluded)
std::vector<double> UniformArcParams(const HermiteSpan& h, double spacing) {
  std::vector<double> s(kDenseSpan + 1, 0.0);
  Eigen::Vector3d prev = h.a;
  for (int k = 1; k <= kDenseSpan; ++k) {
    const Eigen::Vector3d p = h.Point(static_cast<double>(k) / kDenseSpan);
    s[k] = s[k - 1] + (p - prev).norm();
    prev = p;
  }
  const int n = std::max(1, static_cast<int>(std::ceil(s.back() / spacing - 1e-9)));
  std::vector<double> t(n);
  int j = 0;
  for (int i = 0; i < n; ++i) {
    const double target = s.back() * i / n;
    while (j + 1 < kDenseSpan && s[j + 1] < target) ++j;
    const double ds = s[j + 1] - s[j];
    const double a = ds > 0 ? std::clamp((target - s[j]) / ds, 0.0, 1.0) : 0.0;
    t[i] = (j + a) / kDenseSpan;
  }
  return t;
}

void CheckKnots(const std::vector<Eigen::Vector3d>& knots, const Eigen::Vector3d& start_dir, double spacing) {
  if (knots.size() < 2) throw std::invalid_argument("a Catmull-Rom spline needs at least 2 knots");
  for (size_t i = 0; i < knots.size(); ++i) {
    if (!knots[i].allFinite()) throw std::invalid_argument("knot " + std::to_string(i) + " is not finite");
    if (i > 0 && knots[i] == knots[i - 1]) throw std::invalid_argument("knot " + std::to_string(i) + " repeats the one before");
  }
  if (!start_dir.allFinite() || !(start_dir.norm() > 0)) throw std::invalid_argument("start direction must be finite and nonzero");
  if (!(spacing > 0) || !std::isfinite(spacing)) throw std::invalid_argument("spacing must be > 0");
}

}  // namespace

Backbone CatmullRomBackbone(const std::vector<Eigen::Vector3d>& knots, const Eigen::Vector3d& start_dir, double spacing,
                            CatmullRom kind) {
  CheckKnots(knots, start_dir, spacing);
  const std::vector<HermiteSpan> spans = Spans(knots, start_dir.normalized(), kind == CatmullRom::kCentripetal ? 0.5 : 0.0);
  std::vector<Eigen::Vector3d> points, tangents;
  for (const HermiteSpan& h : spans) {
    for (double t : UniformArcParams(h, spacing)) {
      points.push_back(h.Point(t));
      tangents.push_back(h.Velocity(t));
    }
  }
  // the last knot closes the last span
  points.push_back(spans.back().b);
  tangents.push_back(spans.back().mb);
  Backbone b = Backbone::FromPoints(std::move(points));
  b.SetTangents(std::move(tangents));
  return b;
}

std::vector<Eigen::Vector3d> LinkEnds(const Chain& chain, const Pose& X_WB, const std::vector<double>& q) {
  if (static_cast<int>(q.size()) != chain.joints())
    throw std::invalid_argument("LinkEnds: " + std::to_string(q.size()) + " angles for " + std::to_string(chain.joints()) + " joints");
  ChainData data(chain);
  ForwardKinematics(chain, X_WB, q.data(), &data);
  std::vector<Eigen::Vector3d> ends;
  for (const Pose& f : data.frames) ends.push_back(f.p);
  return ends;
}

std::vector<double> RandomJoints(const Chain& chain, double amplitude, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<double> q(chain.joints());
  for (int i = 0; i < chain.joints(); ++i) {
    const double lo = std::max(-amplitude, chain.lower(i)), hi = std::min(amplitude, chain.upper(i));
    // symmetric limits wider than the amplitude: lo = -hi, so u maps to the same scaled angle
    q[i] = lo + u01(rng) * (hi - lo);
  }
  return q;
}

RobotMadeCurve RobotMadeBackbone(const Chain& chain, const Pose& X_WB, const std::vector<double>& q, double spacing,
                                 CatmullRom kind) {
  RobotMadeCurve r;
  r.q = q;
  r.base = X_WB;
  r.ends = LinkEnds(chain, X_WB, q);
  // the chain base frame E_{-1}'s x axis
  const Eigen::Vector3d start_dir = (X_WB * chain.root_offset()).R.col(0);
  r.curve = CatmullRomBackbone(r.ends, start_dir, spacing, kind);
  return r;
}

}  // namespace hyperfit
