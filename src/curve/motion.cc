#include "hyperfit/curve/motion.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>

namespace hyperfit {
namespace {

using V3 = Eigen::Vector3d;

constexpr double kSameStart = 1e-6;      // model units: the base at the curve's start, a morph's two starts
constexpr double kMinEndInterval = 1e-9;  // of the spacing: a follow_the_leader curve's last
                                          // interval this short (rounding) joins the one before
constexpr double kMaxLeadInKink = 0.01;  // rad: follow_the_leader's lead-in (base x) against the
                                         // curve's initial tangent; a larger corner is a cusp-like
                                         // kink no snake follows, and align: tangent gives 0
constexpr double kMaxMorphTangentAngle = 150 * M_PI / 180;  // rad: a morph's two tangents at equal
                                          // normalized arc length; towards 180 deg the blend folds
constexpr int kMorphChecks = 32;         // blends (w = i / 32) the constructor validates
constexpr double kMaxPoints = 2e6;       // points per curve, as the scenario loader's curve limit

std::string Vec(const V3& v) {
  std::ostringstream o;
  o << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return o.str();
}

std::string Num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

// intervals of at most `spacing` covering `length` (the convention of Backbone::Resampled)
int Intervals(double length, double spacing, const char* key) {
  const double n = std::ceil(length / spacing - 1e-9);
  if (!(n <= kMaxPoints))
    throw std::invalid_argument(std::string(key) + ": a curve of length " + Num(length) + " at spacing " + Num(spacing) +
                                " would have more than 2000000 points");
  return std::max(1, static_cast<int>(n));
}

void Positive(double v, const char* key) {
  if (!(v > 0) || !std::isfinite(v)) throw std::invalid_argument(std::string(key) + ": must be positive and finite, got " + Num(v));
}

// a curve from its points and unit tangents, arc lengths the chords' (the FromPoints
// convention), without FromPoints' checks: every construction here keeps its rules
Backbone FromSamples(std::vector<V3> pts, std::vector<V3> tangents) {
  std::vector<double> arc(pts.size(), 0.0);
  for (size_t i = 1; i < pts.size(); ++i) arc[i] = arc[i - 1] + (pts[i] - pts[i - 1]).norm();
  return Backbone::FromParts(std::move(pts), std::move(tangents), std::move(arc));
}

// a polyline's point and interpolated direction at increasing arc lengths
struct Walker {
  const V3* p;  // arc.size() points and directions
  const V3* d;
  const std::vector<double>& arc;
  size_t j = 0;
  void At(double s, V3* point, V3* dir) {
    const size_t last = arc.size() - 2;
    while (j < last && arc[j + 1] < s) ++j;
    const double len = arc[j + 1] - arc[j];
    const double a = len > 0 ? std::clamp((s - arc[j]) / len, 0.0, 1.0) : 0.0;
    *point = p[j] + a * (p[j + 1] - p[j]);
    *dir = ((1 - a) * d[j] + a * d[j + 1]).normalized();
  }
};

// the unit quaternion of the rotation vector v, |v| <= Motion::kMaxWaveTurn: power series in
// (|v| / 2)^2 (no square root, no trigonometric call; the first omitted terms are below 1e-19)
inline Eigen::Quaterniond Exp(const V3& v) {
  static_assert(Motion::kMaxWaveTurn <= 0.5, "the series below is exact to rounding for |v| / 2 <= 0.25 only");
  const double x2 = 0.25 * v.squaredNorm();  // (angle / 2)^2
  // cos(x) and sin(x) / x, Taylor to x^12, Horner's rule with the reciprocal factorials
  const double c =
      1 + x2 * (-1.0 / 2 + x2 * (1.0 / 24 + x2 * (-1.0 / 720 + x2 * (1.0 / 40320 + x2 * (-1.0 / 3628800 + x2 * (1.0 / 479001600))))));
  const double sinc =
      1 + x2 * (-1.0 / 6 + x2 * (1.0 / 120 + x2 * (-1.0 / 5040 + x2 * (1.0 / 362880 + x2 * (-1.0 / 39916800 + x2 * (1.0 / 6227020800))))));
  const double k = 0.5 * sinc;  // sin(angle / 2) / angle
  return Eigen::Quaterniond(c, k * v.x(), k * v.y(), k * v.z());
}

// the x axis of the rotation of a unit quaternion
V3 XAxis(const Eigen::Quaterniond& q) {
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  return V3(1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y));
}

void BaseAtStart(const Backbone& curve, const Pose& base, const std::string& type) {
  if ((base.p - curve.point(0)).norm() > kSameStart)
    throw std::invalid_argument("base: the base " + Vec(base.p) + " is not at the curve's first point " +
                                Vec(curve.point(0)) + ": curve.motion type " + type +
                                " starts the curve at the base (base.pos or align: model put it elsewhere)");
}

// morph's target curve; a CSV file's error keeps its own "<file>:<line>:" form
Backbone MorphTarget(const CurveSpec& to) {
  try {
    return MakeCurve(to);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    if (!to.file.empty() && what.rfind(to.file, 0) == 0) throw std::invalid_argument(what);
    throw std::invalid_argument("curve.motion.to: " + what);
  }
}

}  // namespace

Backbone MakeCurve(const CurveSpec& c) {
  if (c.type == "bezier") return BezierBackbone(c.points, c.spacing);
  if (c.type == "helix") return HelixBackbone(c.radius, c.pitch, c.turns, c.center, c.spacing);
  if (c.type == "polyline") {
    std::vector<V3> pts = c.file.empty() ? c.points : ReadPointsCsv(c.file);
    return Backbone::FromPoints(std::move(pts)).Resampled(c.spacing);
  }
  throw std::invalid_argument("unknown curve type '" + c.type + "'");
}

V3 CurveStart(const CurveSpec& c) {
  if (c.type == "helix") return c.center + V3(c.radius, 0, 0);  // HelixBackbone starts at angle 0
  if (c.type == "polyline" && !c.file.empty()) return ReadPointsCsv(c.file).front();
  if (c.points.empty()) throw std::invalid_argument("curve has no points");
  return c.points.front();
}

double MinimumJerk(double tau) {
  tau = std::clamp(tau, 0.0, 1.0);
  return std::min(1.0, tau * tau * tau * (10 + tau * (-15 + 6 * tau)));  // rounding may pass 1
}

double MinimumJerkRate(double tau) {
  if (!(tau > 0 && tau < 1)) return 0;
  return 30 * tau * tau * (1 - tau) * (1 - tau);
}

Motion::Motion(const MotionSpec& spec, const Backbone& curve, const Pose& base, double robot_length)
    : spec_(spec), curve_(curve), base_(base), path_(curve) {
  if (curve.size() < 2) throw std::invalid_argument("curve: fewer than two points");
  if (!(spec.spacing >= 0) || !std::isfinite(spec.spacing))
    throw std::invalid_argument("curve.spacing: must be positive and finite, got " + Num(spec.spacing));
  spacing_ = spec.spacing > 0 ? spec.spacing : curve.length() / (curve.size() - 1);
  const std::string& type = spec.type;
  if (type.empty()) return;
  if (type == "follow_the_leader") {
    InitFollowTheLeader();
  } else if (type == "serpenoid") {
    InitSerpenoid(robot_length);
  } else if (type == "morph") {
    InitMorph();
  } else if (type == "tip_path") {
    InitTipPath();
  } else {
    throw std::invalid_argument("curve.motion.type: '" + type + "' is not one of: follow_the_leader, serpenoid, morph, tip_path");
  }
}

void Motion::InitFollowTheLeader() {
  kind_ = Kind::kFollowTheLeader;
  const MotionSpec& spec = spec_;
  Positive(spec.speed, "curve.motion.speed");
  Positive(spec.travel, "curve.motion.travel");
  if (spec.profile != "constant" && spec.profile != "minimum_jerk")
    throw std::invalid_argument("curve.motion.profile: '" + spec.profile + "' is not one of: constant, minimum_jerk");
  BaseAtStart(curve_, base_, spec.type);
  lead_dir_ = base_.R.col(0).normalized();
  const double kink = std::acos(std::clamp(lead_dir_.dot(curve_.tangent(0)), -1.0, 1.0));
  if (kink > kMaxLeadInKink)
    throw std::invalid_argument("base.align: follow_the_leader's lead-in runs along the base x axis, " +
                                Num(kink * 180 / M_PI) + " deg off the curve's initial tangent (more than " +
                                Num(kMaxLeadInKink * 180 / M_PI) + "): use base.align: tangent");
  // the base at insertion 0: BuildBase's pose for the lead-in (same orientation, at its start)
  base_.p = curve_.point(0) - spec.travel * lead_dir_;
  Intervals(spec.travel + curve_.length(), spacing_, "curve.motion.travel");
  const int m = Intervals(spec.travel, spacing_, "curve.motion.travel");
  std::vector<V3> pts, tangents;
  pts.reserve(m + curve_.size());
  for (int i = 0; i < m; ++i) pts.push_back(base_.p + (spec.travel * i / m) * lead_dir_);
  tangents.assign(m, lead_dir_);
  pts.insert(pts.end(), curve_.points().begin(), curve_.points().end());
  tangents.insert(tangents.end(), curve_.tangents().begin(), curve_.tangents().end());
  path_ = Backbone::FromPoints(std::move(pts));
  path_.SetTangents(std::move(tangents));
  duration_ = spec.travel / spec.speed;
}

void Motion::InitSerpenoid(double robot_length) {
  kind_ = Kind::kSerpenoid;
  const MotionSpec& spec = spec_;
  for (const auto& [v, key] : {std::pair{spec.amplitude, "curve.motion.amplitude"},
                               std::pair{spec.pitch_amplitude, "curve.motion.pitch_amplitude"}})
    if (!(v >= 0) || !std::isfinite(v)) throw std::invalid_argument(std::string(key) + ": must be >= 0 and finite, got " + Num(v));
  Positive(spec.wavelength, "curve.motion.wavelength");
  Positive(spec.frequency_hz, "curve.motion.frequency_hz");
  if (!std::isfinite(spec.pitch_phase)) throw std::invalid_argument("curve.motion.pitch_phase_deg: not finite");
  Positive(robot_length, "robot length");
  wave_length_ = robot_length * (1 + kSerpenoidLengthMargin);
  const int n = Intervals(wave_length_, spacing_, "curve.motion");
  wave_points_ = n + 1;
  const double turn = std::hypot(spec.amplitude, spec.spatial ? spec.pitch_amplitude : 0.0) * wave_length_ / n;
  if (turn > Motion::kMaxWaveTurn)
    throw std::invalid_argument("curve.motion.amplitude: the wave turns by " + Num(turn) + " rad per point (more than " +
                                Num(Motion::kMaxWaveTurn) + "): lower the amplitude or curve.spacing");
  duration_ = 1 / spec.frequency_hz;
}

void Motion::InitMorph() {
  kind_ = Kind::kMorph;
  Positive(spec_.duration, "curve.motion.duration");
  BaseAtStart(curve_, base_, spec_.type);
  const Backbone to = MorphTarget(spec_.to);
  if ((to.point(0) - curve_.point(0)).norm() > kSameStart)
    throw std::invalid_argument("curve.motion.to: starts at " + Vec(to.point(0)) + ", not at the curve's first point " +
                                Vec(curve_.point(0)) + ": a morph keeps the start");
  const double la = curve_.length(), lb = to.length();
  const int n = Intervals(std::max(la, lb), spacing_, "curve.motion.to");
  from_.resize(n + 1);
  to_.resize(n + 1);
  from_du_.resize(n + 1);
  to_du_.resize(n + 1);
  for (int j = 0; j <= n; ++j) {
    const double u = static_cast<double>(j) / n;
    from_[j] = curve_.PointAt(la * u);
    to_[j] = to.PointAt(lb * u);
    from_du_[j] = la * curve_.TangentAt(la * u);
    to_du_[j] = lb * to.TangentAt(lb * u);
    const double angle = std::acos(std::clamp(from_du_[j].normalized().dot(to_du_[j].normalized()), -1.0, 1.0));
    if (angle > kMaxMorphTangentAngle)
      throw std::invalid_argument("curve.motion.to: at normalized arc length " + Num(u) + " the two curves run " +
                                  Num(angle * 180 / M_PI) + " deg apart (more than " +
                                  Num(kMaxMorphTangentAngle * 180 / M_PI) + "): the blend would fold");
  }
  from_.front() = to_.front() = base_.p;
  from_.back() = curve_.points().back();
  to_.back() = to.points().back();
  duration_ = spec_.duration;
  // every blend a valid curve: checked at kMorphChecks weights, the rest lie between them
  for (int i = 1; i < kMorphChecks; ++i) {
    const double w = static_cast<double>(i) / kMorphChecks;
    try {
      Backbone::FromPoints(std::vector<V3>(Blend(w).curve.points()));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("curve.motion.to: the blend at weight " + Num(w) + " is not a valid curve: " + e.what());
    }
  }
}

void Motion::InitTipPath() {
  kind_ = Kind::kTipPath;
  Positive(spec_.duration, "curve.motion.duration");
  if (spec_.control_points.size() < 2)
    throw std::invalid_argument("curve.motion.control_points: a Bezier path needs at least 2 control points");
  for (size_t i = 0; i < spec_.control_points.size(); ++i)
    if (!spec_.control_points[i].allFinite())
      throw std::invalid_argument("curve.motion.control_points[" + std::to_string(i) + "]: not finite");
  BaseAtStart(curve_, base_, spec_.type);
  duration_ = spec_.duration;
}

double Motion::Insertion(double t) const {
  if (kind_ != Kind::kFollowTheLeader) return 0;
  if (!(t > 0)) return 0;
  if (t >= duration_) return spec_.travel;  // exactly, whatever the rounding of speed t
  if (spec_.profile == "minimum_jerk") return spec_.travel * MinimumJerk(t / duration_);
  return std::min(spec_.speed * t, spec_.travel);
}

Motion::Sample Motion::At(double t) const {
  if (!std::isfinite(t)) throw std::invalid_argument("Motion::At: time " + Num(t) + " is not finite");
  t = std::max(t, 0.0);
  switch (kind_) {
    case Kind::kFollowTheLeader:
      return FollowTheLeader(t);
    case Kind::kSerpenoid:
      return Serpenoid(t);
    case Kind::kMorph:
      return Blend(MinimumJerk(t / duration_));
    case Kind::kTipPath: {
      Sample s{curve_, base_, 0, true, BezierPoint(spec_.control_points, MinimumJerk(t / duration_))};
      return s;
    }
    case Kind::kStatic:
      break;
  }
  return Sample{curve_, base_, 0, false, V3::Zero()};
}

Motion::Sample Motion::FollowTheLeader(double t) const {
  const double travel = spec_.travel, e = Insertion(t);
  const double rest = travel + curve_.length() - e;  // path length from the base on
  // points at whole spacings from the base (the last interval shorter): a point's arc from the
  // base, and so Eq. 1's junctions, stay put as the base slides, where spacings of rest / n
  // would shift every point a little each time n changes
  const int whole = Intervals(rest, spacing_, "curve.motion") - 1;
  const bool short_end = rest - whole * spacing_ > kMinEndInterval * spacing_;
  const int n = short_end ? whole + 1 : std::max(1, whole);
  Sample out;
  out.insertion = e;
  out.base.R = base_.R;
  out.base.p = base_.p + e * lead_dir_;
  std::vector<V3> pts(n + 1), tangents(n + 1);
  Walker walk{curve_.points().begin(), curve_.tangents().begin(), curve_.arcs()};
  for (int i = 0; i <= n; ++i) {
    const double s = i == n ? e + rest : e + spacing_ * i;
    if (i == 0) {
      pts[i] = out.base.p;
      tangents[i] = lead_dir_;
    } else if (s <= travel) {
      pts[i] = base_.p + s * lead_dir_;
      tangents[i] = lead_dir_;
    } else {
      walk.At(s - travel, &pts[i], &tangents[i]);
    }
  }
  pts[n] = curve_.points().back();
  tangents[n] = curve_.tangents().back();
  out.curve = FromSamples(std::move(pts), std::move(tangents));
  return out;
}

Motion::Sample Motion::Serpenoid(double t) const {
  const int n = wave_points_ - 1;
  const double h = wave_length_ / n;
  const double k = 2 * M_PI / spec_.wavelength, wt = 2 * M_PI * spec_.frequency_hz * t;
  const double alpha = spec_.amplitude, beta = spec_.spatial ? spec_.pitch_amplitude : 0.0;
  const double cos_phi = std::cos(spec_.pitch_phase), sin_phi = std::sin(spec_.pitch_phase);
  // the frame's rotation rate (pitch about its y, yaw about its z) from the wave's phase
  // wt - k s as (cos, sin)
  auto rate = [&](double c, double s) { return V3(0, beta == 0 ? 0.0 : beta * (s * cos_phi + c * sin_phi), alpha * s); };
  auto rate_at = [&](double s) { return rate(std::cos(wt - k * s), std::sin(wt - k * s)); };
  // the phase at the points s_i = i h, stepped by the rotation through -k h (it drifts by about
  // 1e-16 per step: 2e-10 after the most points a curve may have)
  const double step_c = std::cos(k * h), step_s = -std::sin(k * h);
  double pc = std::cos(wt), ps = std::sin(wt);
  // chord i runs along the frame at its midpoint s_i + h / 2; the frame turns between two chords
  // by the rate at the point they share (midpoint rule), the first half step by the rate at h / 4.
  // First every turn (independent of one another), then their product along the curve.
  std::vector<Eigen::Quaterniond> turn(n);
  turn[0] = Exp(rate_at(0.25 * h) * (0.5 * h));
  for (int i = 1; i < n; ++i) {
    const double c = pc * step_c - ps * step_s;  // the phase at s_i
    ps = ps * step_c + pc * step_s;
    pc = c;
    turn[i] = Exp(rate(pc, ps) * h);
  }
  // the product in the world frame: the base's orientation first
  Eigen::Quaterniond q = Eigen::Quaterniond(base_.R) * turn[0];
  std::vector<V3> pts(n + 1), tangents(n + 1);
  pts[0] = base_.p;
  tangents[0] = base_.R.col(0);
  V3 previous = tangents[0];
  for (int i = 0; i < n; ++i) {
    if (i > 0) q = q * turn[i];
    const V3 chord = XAxis(q);
    if (i > 0) tangents[i] = (previous + chord).normalized();
    previous = chord;
    pts[i + 1] = pts[i] + h * chord;
  }
  tangents[n] = XAxis(q * Exp(rate_at(n * h) * (0.5 * h)));
  Sample out;
  out.base = base_;
  out.curve = FromSamples(std::move(pts), std::move(tangents));
  return out;
}

Motion::Sample Motion::Blend(double w) const {
  const size_t m = from_.size();
  std::vector<V3> blend(m), du(m);
  std::vector<double> arc(m, 0.0);
  for (size_t j = 0; j < m; ++j) {
    blend[j] = (1 - w) * from_[j] + w * to_[j];
    du[j] = (1 - w) * from_du_[j] + w * to_du_[j];
    if (j > 0) arc[j] = arc[j - 1] + (blend[j] - blend[j - 1]).norm();
  }
  const double length = arc.back();
  const int n = Intervals(length, spacing_, "curve.motion.to");
  std::vector<V3> pts(n + 1), tangents(n + 1);
  Walker walk{blend.data(), du.data(), arc};
  for (int i = 0; i <= n; ++i) walk.At(length * i / n, &pts[i], &tangents[i]);
  pts[0] = blend.front();
  pts[n] = blend.back();
  tangents[0] = du.front().normalized();
  tangents[n] = du.back().normalized();
  Sample out;
  out.base = base_;
  out.curve = FromSamples(std::move(pts), std::move(tangents));
  return out;
}

}  // namespace hyperfit
