// The desired backbone curve as a dense point set (the paper's p_d), and curve generators.
#pragma once

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hyperfit/model/pose.h"

namespace hyperfit {

/// Nearest point of a polyline to a query point.
struct NearestPoint {
  double distance = 0.0;  // Euclidean distance to the polyline
  int segment = 0;        // index i of the segment [point(i), point(i+1)]
  double arc = 0.0;       // arc length of the nearest point from the polyline start
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

/// The nearest point on the smooth curve through the points (Backbone::NearestSmooth).
struct SmoothPoint {
  double distance = 0.0;
  int segment = 0;    // the piece [point(i), point(i+1)] it lies on
  double u = 0.0;     // where on it, 0..1
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d tangent = Eigen::Vector3d::UnitX();  // unit
  bool end = false;   // the curve's first or last point (the distance is to the point itself)
};

/// Read-only 3-vectors that a curve shares with its slices: a slice views its parent's store
/// (copying a module's stretch into every task would cost a control tick a sixth of its time).
class SharedPoints {
 public:
  SharedPoints() = default;
  explicit SharedPoints(std::vector<Eigen::Vector3d> v)
      : store_(std::make_shared<const std::vector<Eigen::Vector3d>>(std::move(v))),
        data_(store_->data()),
        size_(static_cast<int>(store_->size())) {}
  SharedPoints(const SharedPoints&) = default;
  SharedPoints& operator=(const SharedPoints&) = default;
  // a moved-from view is empty, not a view of a store it no longer holds
  SharedPoints(SharedPoints&& o) noexcept : store_(std::move(o.store_)), data_(o.data_), size_(o.size_) {
    o.data_ = nullptr;
    o.size_ = 0;
  }
  SharedPoints& operator=(SharedPoints&& o) noexcept {
    if (this != &o) {
      store_ = std::move(o.store_);
      data_ = o.data_;
      size_ = o.size_;
      o.data_ = nullptr;
      o.size_ = 0;
    }
    return *this;
  }
  /// Elements [first, first + count), sharing this store.
  SharedPoints Sub(int first, int count) const {
    SharedPoints s = *this;
    s.data_ += first;
    s.size_ = count;
    return s;
  }
  int size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const Eigen::Vector3d& operator[](int i) const { return data_[i]; }
  const Eigen::Vector3d& back() const { return data_[size_ - 1]; }
  const Eigen::Vector3d* begin() const { return data_; }
  const Eigen::Vector3d* end() const { return data_ + size_; }
  explicit operator std::vector<Eigen::Vector3d>() const { return {begin(), end()}; }
  bool operator==(const SharedPoints& o) const { return size_ == o.size_ && std::equal(begin(), end(), o.begin()); }
  bool operator!=(const SharedPoints& o) const { return !(*this == o); }

 private:
  std::shared_ptr<const std::vector<Eigen::Vector3d>> store_;
  const Eigen::Vector3d* data_ = nullptr;
  int size_ = 0;
};

/// A point set with cumulative arc length and unit tangents (central differences).
/// Invariants (checked by FromPoints): at least two points, all finite, consecutive points
/// distinct, no cusp (consecutive chords turning by more than `max_turn`).
class Backbone {
 public:
  Backbone() = default;
  /// Validates and wraps `points`. Throws std::invalid_argument naming the first bad point.
  static Backbone FromPoints(std::vector<Eigen::Vector3d> points, double max_turn_rad = 2.0);

  /// A curve from its stored parts (points, unit tangents, arc lengths), as the accessors give
  /// them: exactly the curve they came from, e.g. a module's stretch rebuilt from bytes. Throws
  /// std::invalid_argument on mismatched sizes, fewer than two points or non-finite values.
  static Backbone FromParts(std::vector<Eigen::Vector3d> points, std::vector<Eigen::Vector3d> tangents,
                            std::vector<double> arc);

  /// Replaces the central-difference tangents by exact ones (one per point, normalized here);
  /// throws std::invalid_argument on a size mismatch or a zero or non-finite tangent.
  void SetTangents(std::vector<Eigen::Vector3d> tangents);

  int size() const { return static_cast<int>(points_.size()); }
  const Eigen::Vector3d& point(int i) const { return points_[i]; }
  const SharedPoints& points() const { return points_; }
  /// Cumulative arc length of point i (arc(0) = 0).
  double arc(int i) const { return arc_[i]; }
  double length() const { return arc_.back(); }
  /// Unit tangent at point i.
  const Eigen::Vector3d& tangent(int i) const { return tangent_[i]; }
  const SharedPoints& tangents() const { return tangent_; }
  const std::vector<double>& arcs() const { return arc_; }
  /// The largest arc length between consecutive points.
  double max_spacing() const { return max_spacing_; }

  /// Nearest point on the polyline restricted to points [first, last] (last inclusive;
  /// -1 = the end).
  NearestPoint Nearest(const Eigen::Vector3d& p, int first = 0, int last = -1) const;
  /// The nearest point found walking from segment `from` along the polyline (within points
  /// [first, last]) while the distance falls: a local minimum, a few segments' work. It is
  /// Nearest's answer when p moved little since `from` was its nearest segment and the
  /// polyline does not come back within reach.
  NearestPoint NearestFrom(const Eigen::Vector3d& p, int from, int first, int last) const;
  /// The nearest point to p on the C1 curve through the points with their tangents (a cubic
  /// Hermite piece per segment, its end slopes the tangents times the chord), found from the
  /// polyline's nearest point `near` (near p): where a point must lie on the curve itself, not
  /// on a chord (the sampling's sag, about spacing^2 x curvature / 8, is gone to O(spacing^4)).
  SmoothPoint NearestSmooth(const Eigen::Vector3d& p, const NearestPoint& near) const;
  /// Point and tangent at arc length s (clamped to [0, length]), linearly interpolated.
  Eigen::Vector3d PointAt(double s) const;
  Eigen::Vector3d TangentAt(double s) const;
  /// Index of the last point with arc(i) <= s.
  int IndexAtArc(double s) const;

  /// The same polyline resampled at uniform arc-length spacing (end points kept).
  Backbone Resampled(double spacing) const;
  /// Every point mapped through X (e.g. world to a module's base frame).
  Backbone Transformed(const Pose& X) const;
  /// Points [first, last] as a Backbone of their own (the points and tangents shared, not
  /// copied; the arc lengths from the first point).
  Backbone Slice(int first, int last) const;
  /// Every m-th point (0, m, 2m, ..., and the last), with their tangents and arc lengths;
  /// point i of the result is point min(i m, size - 1) of this curve. m = 1: a copy.
  Backbone Thinned(int m) const;

 private:
  void Finish(std::vector<Eigen::Vector3d> points);  // takes the points, computes arc length and tangents
  void Balls();   // bounding balls of runs of kBall segments (Nearest skips far runs), and
                  // the largest spacing
  /// A ball holding points [c * kBall - ball_offset_, (c + 1) * kBall - ball_offset_] (so
  /// segments of run c), and maybe more: a slice keeps the runs of the curve it came from.
  struct Ball {
    Eigen::Vector3d center;
    double radius;
  };
  static constexpr int kBall = 16;
  SharedPoints points_, tangent_;
  std::vector<double> arc_;
  std::vector<Ball> balls_;
  double max_spacing_ = 0;
  int ball_offset_ = 0;  // in [0, kBall): the first run starts this many segments before point 0
};

/// A ball holding points[0 .. count) (centre of their bounding box): returns the radius,
/// inflated (relative and absolute 1e-9) so that rounding, here or in a rigid transform of the
/// ball, never puts a point outside it. For nearest-point searches that skip far runs.
double BoundingBall(const Eigen::Vector3d* points, int count, Eigen::Vector3d* center);

/// Bézier curve of any degree (Eq. 9 of the paper, generalised), sampled at uniform arc-length
/// spacing with every sample exactly on the curve. Throws std::invalid_argument on < 2 control
/// points, non-finite values or spacing <= 0.
Backbone BezierBackbone(const std::vector<Eigen::Vector3d>& control, double spacing);

/// The Bézier point at parameter t in [0, 1] (de Casteljau).
Eigen::Vector3d BezierPoint(const std::vector<Eigen::Vector3d>& control, double t);

/// A helix about the +z axis through `center`: radius, rise per turn, number of turns,
/// starting at angle 0, sampled at uniform arc-length spacing.
Backbone HelixBackbone(double radius, double pitch, double turns, const Eigen::Vector3d& center,
                       double spacing);

/// Points of a CSV file (columns x,y,z; an optional header line; '#' comments). Throws
/// std::runtime_error "<file>:<line>: ..." on a malformed or non-finite value.
std::vector<Eigen::Vector3d> ReadPointsCsv(const std::string& path);

}  // namespace hyperfit
