#include "hyperfit/curve/backbone.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace hyperfit {
namespace {

constexpr double kMaxSamples = 1e8;  // resampled points: beyond this the int count overflows soon

std::string Vec(const Eigen::Vector3d& v) {
  std::ostringstream o;
  o << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return o.str();
}

// samples a parametric curve densely, then picks points at uniform arc-length spacing,
// re-evaluating the curve at the interpolated parameter so that every point is on it
template <typename F>
std::vector<Eigen::Vector3d> UniformArc(F&& f, double spacing, int dense, std::vector<double>* params = nullptr) {
  std::vector<double> t(dense + 1), s(dense + 1);
  Eigen::Vector3d prev = f(0.0);
  s[0] = 0.0;
  for (int i = 0; i <= dense; ++i) {
    t[i] = static_cast<double>(i) / dense;
    if (i > 0) {
      const Eigen::Vector3d p = f(t[i]);
      s[i] = s[i - 1] + (p - prev).norm();
      prev = p;
    }
  }
  const double total = s.back();
  if (!(total > 0)) throw std::invalid_argument("curve has zero length");
  if (!std::isfinite(total) || total / spacing > kMaxSamples)
    throw std::invalid_argument("curve is too long for its spacing (more than 1e8 points)");
  const int n = std::max(1, static_cast<int>(std::ceil(total / spacing - 1e-9)));
  std::vector<Eigen::Vector3d> out;
  out.reserve(n + 1);
  int j = 0;
  for (int i = 0; i <= n; ++i) {
    const double target = total * i / n;
    while (j + 1 < dense && s[j + 1] < target) ++j;
    const double ds = s[j + 1] - s[j];
    const double a = ds > 0 ? std::clamp((target - s[j]) / ds, 0.0, 1.0) : 0.0;
    const double tt = t[j] + a * (t[j + 1] - t[j]);
    out.push_back(f(tt));
    if (params) params->push_back(tt);
  }
  return out;
}

}  // namespace

Backbone Backbone::FromPoints(std::vector<Eigen::Vector3d> points, double max_turn_rad) {
  if (points.size() < 2) throw std::invalid_argument("curve needs at least two points, got " + std::to_string(points.size()));
  for (size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite()) throw std::invalid_argument("curve point " + std::to_string(i) + " is not finite");
  for (size_t i = 0; i + 1 < points.size(); ++i)
    if ((points[i + 1] - points[i]).norm() <= 1e-12)
      throw std::invalid_argument("curve points " + std::to_string(i) + " and " + std::to_string(i + 1) +
                                  " repeat " + Vec(points[i]));
  for (size_t i = 1; i + 1 < points.size(); ++i) {
    const Eigen::Vector3d a = (points[i] - points[i - 1]).normalized(), b = (points[i + 1] - points[i]).normalized();
    const double turn = std::acos(std::clamp(a.dot(b), -1.0, 1.0));
    if (turn > max_turn_rad)
      throw std::invalid_argument("curve has a cusp at point " + std::to_string(i) + " " + Vec(points[i]) +
                                  " (turns by " + std::to_string(turn * 180 / M_PI) + " deg)");
  }
  Backbone b;
  b.Finish(std::move(points));
  if (!std::isfinite(b.length())) throw std::invalid_argument("curve length is not finite (points too far apart)");
  return b;
}

void Backbone::Finish(std::vector<Eigen::Vector3d> points) {
  points_ = SharedPoints(std::move(points));
  const int n = size();
  arc_.assign(n, 0.0);
  for (int i = 1; i < n; ++i) arc_[i] = arc_[i - 1] + (points_[i] - points_[i - 1]).norm();
  std::vector<Eigen::Vector3d> tangent(n, Eigen::Vector3d::UnitX());
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d t;
    if (n == 2) {
      t = points_[1] - points_[0];
    } else if (i == 0) {  // second-order one-sided differences at the ends
      const double h1 = arc_[1] - arc_[0], h2 = arc_[2] - arc_[0];
      t = -(h1 + h2) / (h1 * h2) * points_[0] + h2 / (h1 * (h2 - h1)) * points_[1] - h1 / (h2 * (h2 - h1)) * points_[2];
    } else if (i == n - 1) {
      const double h1 = arc_[n - 1] - arc_[n - 2], h2 = arc_[n - 1] - arc_[n - 3];
      t = (h1 + h2) / (h1 * h2) * points_[n - 1] - h2 / (h1 * (h2 - h1)) * points_[n - 2] + h1 / (h2 * (h2 - h1)) * points_[n - 3];
    } else {  // central difference, second order on non-uniform spacing
      const double hm = arc_[i] - arc_[i - 1], hp = arc_[i + 1] - arc_[i];
      t = (hm / (hp * (hm + hp))) * points_[i + 1] + ((hp - hm) / (hm * hp)) * points_[i] - (hp / (hm * (hm + hp))) * points_[i - 1];
    }
    const double norm = t.norm();
    tangent[i] = norm > 0 ? Eigen::Vector3d(t / norm) : (points_[std::min(i + 1, n - 1)] - points_[std::max(i - 1, 0)]).normalized();
  }
  tangent_ = SharedPoints(std::move(tangent));
  Balls();
}

double BoundingBall(const Eigen::Vector3d* points, int count, Eigen::Vector3d* center) {
  Eigen::Vector3d lo = points[0], hi = points[0];
  for (int i = 1; i < count; ++i) {
    lo = lo.cwiseMin(points[i]);
    hi = hi.cwiseMax(points[i]);
  }
  *center = 0.5 * (lo + hi);
  double r2 = 0;
  for (int i = 0; i < count; ++i) r2 = std::max(r2, (points[i] - *center).squaredNorm());
  return std::sqrt(r2) * (1 + 1e-9) + 1e-9;
}

void Backbone::Balls() {
  const int segs = size() - 1;
  max_spacing_ = 0;
  ball_offset_ = 0;
  for (int i = 0; i < segs; ++i) max_spacing_ = std::max(max_spacing_, arc_[i + 1] - arc_[i]);
  const int nb = segs > 0 ? (segs + kBall - 1) / kBall : 0;
  balls_.resize(nb);
  for (int c = 0; c < nb; ++c) {
    const int a = c * kBall, b = std::min(segs, a + kBall);  // points a..b
    balls_[c].radius = BoundingBall(points_.begin() + a, b - a + 1, &balls_[c].center);
  }
}

NearestPoint Backbone::Nearest(const Eigen::Vector3d& p, int first, int last) const {
  if (last < 0 || last >= size()) last = size() - 1;
  first = std::clamp(first, 0, last);
  NearestPoint best;
  best.distance = (p - points_[first]).norm();
  best.segment = std::min(first, size() - 2);
  best.arc = arc_[first];
  best.point = points_[first];
  double best2 = best.distance * best.distance;
  // segment i; the nearest wins, and of equally near ones the lowest index (as a plain scan's
  // first strictly nearer one), whatever order the segments are visited in
  auto visit = [&](int i) {
    const Eigen::Vector3d d = points_[i + 1] - points_[i];
    const double len2 = d.squaredNorm();
    const double a = std::clamp((p - points_[i]).dot(d) / len2, 0.0, 1.0);
    const Eigen::Vector3d q = points_[i] + a * d;
    const double dist2 = (p - q).squaredNorm();
    if (dist2 < best2 || (dist2 == best2 && i < best.segment)) {
      best2 = dist2;
      best.segment = i;
      best.arc = arc_[i] + a * (arc_[i + 1] - arc_[i]);
      best.point = q;
    }
  };
  if (last - first <= 2 * kBall || balls_.empty()) {
    for (int i = first; i < last; ++i) visit(i);
  } else {
    // Same answer as the plain scan, visiting only the runs whose ball comes within the best
    // distance known: first the run with the nearest ball centre, then the others in order.
    const int c0 = (first + ball_offset_) / kBall, c1 = (last - 1 + ball_offset_) / kBall;
    int cn = c0;
    double dmin = std::numeric_limits<double>::infinity();
    for (int c = c0; c <= c1; ++c) {
      const double d2 = (p - balls_[c].center).squaredNorm();
      if (d2 < dmin) {
        dmin = d2;
        cn = c;
      }
    }
    auto run = [&](int c) {
      const int a = c * kBall - ball_offset_;
      for (int i = std::max(first, a); i < std::min(last, a + kBall); ++i) visit(i);
    };
    run(cn);
    for (int c = c0; c <= c1; ++c) {
      if (c == cn) continue;
      const double reach = balls_[c].radius + std::sqrt(best2);
      if ((p - balls_[c].center).squaredNorm() > reach * reach * (1 + 1e-10)) continue;  // all farther
      run(c);
    }
  }
  best.distance = std::sqrt(best2);
  return best;
}

namespace {

// piece i of the Hermite curve at u: its point and its first and second derivatives in u
struct HermitePiece {
  Eigen::Vector3d p0, p1, m0, m1;
  void At(double u, Eigen::Vector3d* x, Eigen::Vector3d* dx, Eigen::Vector3d* ddx) const {
    const double u2 = u * u, u3 = u2 * u;
    *x = (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * p1 + (u3 - u2) * m1;
    *dx = (6 * u2 - 6 * u) * p0 + (3 * u2 - 4 * u + 1) * m0 + (-6 * u2 + 6 * u) * p1 + (3 * u2 - 2 * u) * m1;
    *ddx = (12 * u - 6) * p0 + (6 * u - 4) * m0 + (-12 * u + 6) * p1 + (6 * u - 2) * m1;
  }
};

}  // namespace

SmoothPoint Backbone::NearestSmooth(const Eigen::Vector3d& p, const NearestPoint& near) const {
  SmoothPoint best;
  if (size() < 2) {
    best.point = size() ? points_[0] : Eigen::Vector3d::Zero();
    best.distance = (p - best.point).norm();
    best.end = true;
    return best;
  }
  constexpr int kNewton = 8;  // Newton steps on one piece (quadratic from the chord's answer)
  constexpr int kHops = 4;    // pieces walked when the answer leaves one at an end
  int i = std::clamp(near.segment, 0, size() - 2);
  const Eigen::Vector3d chord = points_[i + 1] - points_[i];
  double u = chord.squaredNorm() > 0 ? std::clamp((near.point - points_[i]).dot(chord) / chord.squaredNorm(), 0.0, 1.0) : 0;
  Eigen::Vector3d x, dx, ddx;
  for (int hop = 0; hop < kHops; ++hop) {
    const double L = (points_[i + 1] - points_[i]).norm();
    const HermitePiece h{points_[i], points_[i + 1], L * tangent_[i], L * tangent_[i + 1]};
    for (int it = 0; it < kNewton; ++it) {
      h.At(u, &x, &dx, &ddx);
      const double g = (x - p).dot(dx), H = dx.squaredNorm() + (x - p).dot(ddx);
      const double step = H > 0 ? -g / H : (g > 0 ? -0.5 : 0.5);
      u = std::clamp(u + step, 0.0, 1.0);
      if (std::abs(step) < 1e-14) break;
    }
    h.At(u, &x, &dx, &ddx);
    const double g = (x - p).dot(dx);
    // at a piece's end with the distance still falling beyond it: the next piece
    if (u <= 0 && g > 0 && i > 0) {
      --i, u = 1;
    } else if (u >= 1 && g < 0 && i + 2 < size()) {
      ++i, u = 0;
    } else {
      break;
    }
  }
  best.segment = i;
  best.u = u;
  best.point = x;
  best.tangent = dx.norm() > 0 ? Eigen::Vector3d(dx.normalized()) : tangent_[i];
  best.distance = (p - x).norm();
  best.end = (i == 0 && u <= 0) || (i + 2 == size() && u >= 1);
  return best;
}

NearestPoint Backbone::NearestFrom(const Eigen::Vector3d& p, int from, int first, int last) const {
  if (last < 0 || last >= size()) last = size() - 1;
  first = std::clamp(first, 0, last);
  if (last - first < 1) return Nearest(p, first, last);
  // segment i's nearest point to p, and its squared distance
  auto dist2 = [&](int i, double* a) {
    const Eigen::Vector3d d = points_[i + 1] - points_[i];
    *a = std::clamp((p - points_[i]).dot(d) / d.squaredNorm(), 0.0, 1.0);
    return (p - points_[i] - *a * d).squaredNorm();
  };
  int i = std::clamp(from, first, last - 1);
  double a = 0, next_a = 0;
  double best2 = dist2(i, &a);
  for (const int step : {1, -1}) {
    bool moved = false;
    for (int j = i + step; j >= first && j < last; j += step) {
      const double d2 = dist2(j, &next_a);
      if (!(d2 < best2)) break;
      best2 = d2;
      a = next_a;
      i = j;
      moved = true;
    }
    if (moved) break;  // a minimum on this side: the other side only grows
  }
  NearestPoint best;
  best.segment = i;
  best.point = points_[i] + a * (points_[i + 1] - points_[i]);
  best.arc = arc_[i] + a * (arc_[i + 1] - arc_[i]);
  best.distance = std::sqrt(best2);
  return best;
}

int Backbone::IndexAtArc(double s) const {
  auto it = std::upper_bound(arc_.begin(), arc_.end(), s);
  return std::max(0, static_cast<int>(it - arc_.begin()) - 1);
}

Eigen::Vector3d Backbone::PointAt(double s) const {
  s = std::clamp(s, 0.0, length());
  const int i = std::min(IndexAtArc(s), size() - 2);
  const double a = (s - arc_[i]) / (arc_[i + 1] - arc_[i]);
  return points_[i] + a * (points_[i + 1] - points_[i]);
}

Eigen::Vector3d Backbone::TangentAt(double s) const {
  s = std::clamp(s, 0.0, length());
  const int i = std::min(IndexAtArc(s), size() - 2);
  const double a = (s - arc_[i]) / (arc_[i + 1] - arc_[i]);
  return ((1 - a) * tangent_[i] + a * tangent_[i + 1]).normalized();
}

Backbone Backbone::FromParts(std::vector<Eigen::Vector3d> points, std::vector<Eigen::Vector3d> tangents,
                             std::vector<double> arc) {
  if (points.size() < 2 || tangents.size() != points.size() || arc.size() != points.size())
    throw std::invalid_argument("curve parts: " + std::to_string(points.size()) + " points, " +
                                std::to_string(tangents.size()) + " tangents, " + std::to_string(arc.size()) +
                                " arc lengths");
  for (size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite() || !tangents[i].allFinite() || !std::isfinite(arc[i]))
      throw std::invalid_argument("curve parts: point " + std::to_string(i) + " is not finite");
  Backbone b;
  b.points_ = SharedPoints(std::move(points));
  b.tangent_ = SharedPoints(std::move(tangents));
  b.arc_ = std::move(arc);
  b.Balls();
  return b;
}

void Backbone::SetTangents(std::vector<Eigen::Vector3d> tangents) {
  if (static_cast<int>(tangents.size()) != size())
    throw std::invalid_argument("curve: " + std::to_string(tangents.size()) + " tangents for " + std::to_string(size()) + " points");
  for (size_t i = 0; i < tangents.size(); ++i) {
    const double l = tangents[i].norm();
    if (!(l > 1e-12) || !std::isfinite(l))
      throw std::invalid_argument("curve: tangent " + std::to_string(i) + " is zero or not finite (a cusp of the parametrization)");
    tangents[i] /= l;
  }
  tangent_ = SharedPoints(std::move(tangents));
}

Backbone Backbone::Resampled(double spacing) const {
  if (!(spacing > 0) || !std::isfinite(spacing)) throw std::invalid_argument("spacing must be > 0");
  if (!std::isfinite(length()) || length() / spacing > kMaxSamples)
    throw std::invalid_argument("curve is too long for its spacing (more than 1e8 points)");
  const int n = std::max(1, static_cast<int>(std::ceil(length() / spacing - 1e-9)));
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(n + 1);
  for (int i = 0; i <= n; ++i) pts.push_back(PointAt(length() * i / n));
  return FromPoints(std::move(pts), M_PI);
}

Backbone Backbone::Transformed(const Pose& X) const {
  Backbone b;
  std::vector<Eigen::Vector3d> points, tangents;
  points.reserve(size());
  for (const auto& p : points_) points.push_back(X * p);
  b.points_ = SharedPoints(std::move(points));
  b.arc_ = arc_;
  tangents.reserve(size());
  for (const auto& t : tangent_) tangents.push_back(X.R * t);
  b.tangent_ = SharedPoints(std::move(tangents));
  b.balls_.reserve(balls_.size());
  for (const Ball& c : balls_) b.balls_.push_back(Ball{X * c.center, c.radius});  // rigid: radii kept
  b.max_spacing_ = max_spacing_;
  b.ball_offset_ = ball_offset_;
  return b;
}

Backbone Backbone::Slice(int first, int last) const {
  Backbone b;
  b.points_ = points_.Sub(first, last - first + 1);
  b.tangent_ = tangent_.Sub(first, last - first + 1);
  b.arc_.assign(arc_.begin() + first, arc_.begin() + last + 1);
  for (double& s : b.arc_) s -= arc_[first];
  if (balls_.empty() || b.size() < 2) {
    b.Balls();
    return b;
  }
  // the runs of this curve that hold the slice's segments: their balls hold its points
  const int c0 = (first + ball_offset_) / kBall, c1 = (last - 1 + ball_offset_) / kBall;
  b.ball_offset_ = (first + ball_offset_) % kBall;
  b.balls_.assign(balls_.begin() + c0, balls_.begin() + c1 + 1);
  for (int i = 0; i + 1 < b.size(); ++i) b.max_spacing_ = std::max(b.max_spacing_, b.arc_[i + 1] - b.arc_[i]);
  return b;
}

Backbone Backbone::Thinned(int m) const {
  if (m <= 1) return *this;
  Backbone b;
  const int n = size();
  std::vector<Eigen::Vector3d> points, tangents;
  for (int i = 0;; i = std::min(i + m, n - 1)) {
    points.push_back(points_[i]);
    tangents.push_back(tangent_[i]);
    b.arc_.push_back(arc_[i]);  // the curve's own arc length, not the chords'
    if (i == n - 1) break;
  }
  b.points_ = SharedPoints(std::move(points));
  b.tangent_ = SharedPoints(std::move(tangents));
  b.Balls();
  return b;
}

Eigen::Vector3d BezierPoint(const std::vector<Eigen::Vector3d>& control, double t) {
  // de Casteljau on a small stack copy for the common degrees
  const int n = static_cast<int>(control.size());
  std::vector<Eigen::Vector3d> b(control);
  for (int r = 1; r < n; ++r)
    for (int i = 0; i < n - r; ++i) b[i] = (1.0 - t) * b[i] + t * b[i + 1];
  return b[0];
}

Backbone BezierBackbone(const std::vector<Eigen::Vector3d>& control, double spacing) {
  if (control.size() < 2) throw std::invalid_argument("a Bezier curve needs at least 2 control points");
  for (size_t i = 0; i < control.size(); ++i)
    if (!control[i].allFinite()) throw std::invalid_argument("control point " + std::to_string(i) + " is not finite");
  if (!(spacing > 0) || !std::isfinite(spacing)) throw std::invalid_argument("spacing must be > 0");
  std::vector<double> t;
  Backbone b = Backbone::FromPoints(UniformArc([&](double u) { return BezierPoint(control, u); }, spacing, 20000, &t));
  // exact tangents from the derivative (a Bezier curve of the control point differences)
  std::vector<Eigen::Vector3d> diff;
  for (size_t i = 0; i + 1 < control.size(); ++i) diff.push_back(control[i + 1] - control[i]);
  std::vector<Eigen::Vector3d> tangents(t.size());
  for (size_t i = 0; i < t.size(); ++i) tangents[i] = BezierPoint(diff, t[i]);
  b.SetTangents(std::move(tangents));
  return b;
}

Backbone HelixBackbone(double radius, double pitch, double turns, const Eigen::Vector3d& center, double spacing) {
  if (!(radius > 0) || !std::isfinite(radius)) throw std::invalid_argument("helix radius must be > 0");
  if (!std::isfinite(pitch)) throw std::invalid_argument("helix pitch must be finite");
  if (!(turns > 0) || !std::isfinite(turns)) throw std::invalid_argument("helix turns must be > 0");
  if (!(spacing > 0) || !std::isfinite(spacing)) throw std::invalid_argument("spacing must be > 0");
  auto f = [&](double t) {
    const double a = 2 * M_PI * turns * t;
    return Eigen::Vector3d(center.x() + radius * std::cos(a), center.y() + radius * std::sin(a), center.z() + pitch * turns * t);
  };
  std::vector<double> t;
  Backbone b = Backbone::FromPoints(UniformArc(f, spacing, 20000, &t));
  std::vector<Eigen::Vector3d> tangents(t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    const double a = 2 * M_PI * turns * t[i];
    tangents[i] = Eigen::Vector3d(-2 * M_PI * turns * radius * std::sin(a), 2 * M_PI * turns * radius * std::cos(a), pitch * turns);
  }
  b.SetTangents(std::move(tangents));
  return b;
}

std::vector<Eigen::Vector3d> ReadPointsCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open curve file");
  std::vector<Eigen::Vector3d> pts;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ss(line);
    std::string tok[4];
    int count = 0;
    while (count < 4 && ss >> tok[count]) ++count;
    if (count != 3) {
      if (pts.empty() && lineno == 1 && std::isalpha(static_cast<unsigned char>(tok[0][0]))) continue;  // header
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": expected 3 values x,y,z, got " + std::to_string(count));
    }
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) {
      char* end = nullptr;
      p[k] = std::strtod(tok[k].c_str(), &end);
      if (end == tok[k].c_str() || *end != '\0') {
        if (pts.empty() && lineno == 1) { p.setConstant(NAN); break; }
        throw std::runtime_error(path + ":" + std::to_string(lineno) + ": '" + tok[k] + "' is not a number");
      }
      if (!std::isfinite(p[k])) throw std::runtime_error(path + ":" + std::to_string(lineno) + ": value '" + tok[k] + "' is not finite");
    }
    if (p.hasNaN()) continue;  // header line
    pts.push_back(p);
  }
  if (pts.size() < 2) throw std::runtime_error(path + ": needs at least two points, found " + std::to_string(pts.size()));
  return pts;
}

}  // namespace hyperfit
