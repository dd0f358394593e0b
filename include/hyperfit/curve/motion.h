// Time-varying desired backbones (scenario key curve.motion): the curve, the base pose and the
// tip target at each time, for the control loop to solve each control tick.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/model/pose.h"

namespace hyperfit {

/// A desired backbone curve as a scenario describes it (scenario keys curve.* and
/// curve.motion.to.*); MakeCurve builds it.
struct CurveSpec {
  std::string type = "bezier";              // bezier | polyline | helix
  std::vector<Eigen::Vector3d> points;      // Bézier control points or polyline points
  std::string file;                         // polyline: CSV file of points (resolved path)
  double radius = 5, pitch = 3, turns = 2;  // helix
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // helix axis point
  double spacing = 0.02;                    // resampling spacing of the point set
};

/// The curve a spec describes (world), sampled at its spacing. Throws std::invalid_argument
/// (bad values) or std::runtime_error (a CSV file's error, "<file>:<line>: ...").
Backbone MakeCurve(const CurveSpec& c);

/// The first point of the curve a spec describes, without building it (a CSV file is read).
Eigen::Vector3d CurveStart(const CurveSpec& c);

/// How the desired backbone moves (scenario key curve.motion). Plain settings; the scenario
/// loader validates them, the Motion constructor checks what depends on the built curve.
struct MotionSpec {
  std::string type;      // "" (static: no curve.motion) | follow_the_leader | serpenoid | morph | tip_path
  double spacing = 0;    // resampling spacing of the curves Motion::At returns (model units);
                         // the scenario loader copies curve.spacing; 0: the curve's own mean spacing

  // follow_the_leader: the scenario's curve is the path the head traces. A straight lead-in of
  // length `travel` along the base's x axis (the insertion slide's axis) ends at the curve's first
  // point; the base starts at the lead-in's start, keeps its orientation, and slides along its x
  // axis by the insertion; the desired curve is the path from the base on.
  double speed = 1;                  // model units per second (mean speed with minimum_jerk)
  double travel = 0;                 // lead-in length = the base's total travel (model units)
  std::string profile = "constant";  // constant: insertion = min(speed t, travel);
                                     // minimum_jerk: travel * w(t speed / travel), at rest at both ends

  // serpenoid (Hirose): the curvature wave kappa(s, t) = amplitude sin(omega t - k s), omega =
  // 2 pi frequency_hz, k = 2 pi / wavelength, s the arc length from the base, integrated from the
  // base pose as a moving frame: the yaw wave about the frame's z (positive: the tangent turns to
  // +y); spatial adds pitch_amplitude sin(omega t - k s + pitch_phase) about the frame's y
  // (positive: the tangent turns to -z). Planar: the curve stays in the base's x-y plane.
  double amplitude = 0;         // curvature (1 / model unit): a joint whose links span l bends by
                                // about amplitude l (a yaw-pitch snake's yaw joints: l = 2 links)
  double wavelength = 1;        // model units (2 pi / k)
  double frequency_hz = 1;      // temporal frequency (omega / 2 pi), 1/s
  bool spatial = false;         // add the pitch wave (sidewinding-like)
  double pitch_amplitude = 0;   // curvature (1 / model unit), spatial only
  double pitch_phase = M_PI / 2;  // rad (scenario key pitch_phase_deg, degrees), spatial only

  // morph: from the scenario's curve to `to` over `duration`: both sampled at the same
  // normalized arc lengths, blended point by point with the weight MinimumJerk(t / duration),
  // resampled at the spacing; the base stays. tip_path: the curve stays, the tip target follows
  // the Bézier curve `control_points`: tip(t) = bezier(MinimumJerk(t / duration)).
  CurveSpec to;                               // morph: the final curve (starts where the curve does)
  double duration = 1;                        // seconds
  std::vector<Eigen::Vector3d> control_points;  // tip_path: the tip target's Bézier path (world)
};

/// The control loop's rate in simulated time (scenario key control.rate_hz).
struct ControlSpec {
  double rate_hz = 100;            // (0, 10000]
  int replan_ticks = 0;            // a plan applies this many ticks after it is asked for (0: about 40 ms)
  double joint_speed_limit = 0;    // rad/s, at most the model's (0: the model's)
};

/// Minimum-jerk blend weight w(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 of tau clamped to [0, 1].
double MinimumJerk(double tau);
/// Its rate dw/dtau = 30 tau^2 (1 - tau)^2, 0 outside (0, 1); its peak, at tau = 1/2, is 1.875.
double MinimumJerkRate(double tau);
/// MinimumJerkRate's peak: a blend of a joint by dq over T seconds peaks at 1.875 dq / T.
constexpr double kMinimumJerkPeakRate = 1.875;

/// The desired backbone at each time, for one scenario. Everything that does not depend on the
/// time (the path, a morph's two curves at common normalized arc lengths, the checks) is done by
/// the constructor; At makes one pass over the points (2000 points: well under one
/// Backbone::Resampled of the same curve, test Motion.AtIsCheapEnoughForTheControlLoop).
class Motion {
 public:
  /// `curve` is the scenario's curve (BuildCurve), `base` the scenario's base pose (BuildBase),
  /// `robot_length` the chain's length (sum of links). Throws std::invalid_argument, the message
  /// starting with the scenario key it concerns (e.g. "curve.motion.to: ..."), when the motion
  /// cannot be built for this curve and base: follow_the_leader, morph and tip_path need the base
  /// at the curve's first point; follow_the_leader also the base x axis along the curve's initial
  /// tangent; morph's two curves start at the same point, never run more than 150 degrees apart
  /// at equal normalized arc length, and blend into valid curves.
  Motion(const MotionSpec& spec, const Backbone& curve, const Pose& base, double robot_length);

  /// False for a static scenario (no curve.motion): At gives the curve and the base at any time.
  bool moving() const { return kind_ != Kind::kStatic; }
  /// True for serpenoid: the shape repeats with period duration() and never holds.
  bool periodic() const { return kind_ == Kind::kSerpenoid; }
  /// The motion's natural duration (s): follow_the_leader travel / speed; morph and tip_path
  /// their duration; serpenoid one period (1 / frequency_hz); 0 static.
  double duration() const { return duration_; }

  struct Sample {
    Backbone curve;          // desired curve, world frame, starting exactly at base.p
    Pose base;               // the robot root body's pose
    double insertion = 0;    // follow_the_leader: the slide joint's position (along base x), else 0
    bool has_tip = false;    // tip_path: `tip` is the tip target
    Eigen::Vector3d tip = Eigen::Vector3d::Zero();
  };
  /// The desired curve (world frame, starting at the robot's base), the base pose, the insertion
  /// and, for tip_path, the tip target, at time t >= 0 (t < 0 is taken as 0; held after the
  /// motion ends, except serpenoid). Every curve is a valid Backbone (the FromPoints rules) at
  /// the spacing; tangents are the curve's own (exact where the source curve's are).
  Sample At(double t) const;

  /// follow_the_leader: the insertion at time t (model units, in [0, travel]); 0 otherwise.
  double Insertion(double t) const;
  /// follow_the_leader: the whole fixed path (lead-in, then the scenario's curve) the head
  /// traces; otherwise the scenario's curve.
  const Backbone& path() const { return path_; }
  /// serpenoid: the length of every curve At gives, robot_length (1 + kSerpenoidLengthMargin).
  double serpenoid_length() const { return wave_length_; }

  /// serpenoid: the curve is this much longer than the robot (relative). The link ends are chords
  /// of the curve, so a bent robot covers more arc than its length: by the factor
  /// 1 / sinc(theta / 2) for a joint angle theta between two chords, 1.065 at the +-70 deg joint
  /// limit. Ten percent covers it, with room for the last module's end search.
  static constexpr double kSerpenoidLengthMargin = 0.1;
  /// serpenoid: the largest turn between two points (rad), the curvature amplitude times the
  /// spacing; beyond it the points no longer resolve the wave.
  static constexpr double kMaxWaveTurn = 0.5;

 private:
  enum class Kind { kStatic, kFollowTheLeader, kSerpenoid, kMorph, kTipPath };
  // the constructor's part for each type: checks spec_ and sets what At needs
  void InitFollowTheLeader();
  void InitSerpenoid(double robot_length);
  void InitMorph();
  void InitTipPath();
  Sample FollowTheLeader(double t) const;
  Sample Serpenoid(double t) const;
  Sample Blend(double w) const;  // morph at blend weight w

  Kind kind_ = Kind::kStatic;
  MotionSpec spec_;
  Backbone curve_;      // the scenario's curve
  Pose base_;           // the scenario's base (follow_the_leader: at the lead-in's start)
  double spacing_ = 0;  // resampling spacing
  double duration_ = 0;
  Backbone path_;       // see path()
  Eigen::Vector3d lead_dir_ = Eigen::Vector3d::UnitX();  // follow_the_leader: base x (world)
  double wave_length_ = 0;  // serpenoid
  int wave_points_ = 0;     // serpenoid: points per curve (intervals + 1)
  // morph: both curves at the same normalized arc lengths u_j = j / (size - 1), and their
  // derivatives d/du (length times the unit tangent)
  std::vector<Eigen::Vector3d> from_, to_, from_du_, to_du_;
};

}  // namespace hyperfit
