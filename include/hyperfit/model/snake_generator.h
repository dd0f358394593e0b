// Writes MJCF models of serial snake robots: any number of hinge joints, any repeating axis
// pattern, optionally on an actuated insertion carriage. The committed models/*.xml are this
// generator's output (a test checks them).
#pragma once

#include <string>
#include <vector>

namespace hyperfit {

/// One joint of a repeating pattern: its axis in the body frame and the length of the link
/// that follows it (0 puts the next joint at the same point, as in a universal joint).
struct JointPattern {
  char axis = 'z';          // 'x' roll, 'y' pitch, 'z' yaw (body frame; links run along +x)
  double link_scale = 1.0;  // link length as a multiple of SnakeSpec::link_length
};

/// Parameters of a generated snake.
///
/// Servos: MuJoCo's Euler integrator with `<position>` servos (force kp*(ctrl - q)) whose
/// velocity gain is the joint's `damping` (force -damping*qdot, which Euler integrates
/// implicitly, so the stiff proximal servos are stable at a 2 ms step). Each joint i is sized for
/// the inertia it carries in the straight pose *with the rest of the chain coupled to it*:
/// J_i = sum_j |M_ij| (a row of the joint-space mass matrix, armature included), and
/// kp_i = w^2 J_i, damping_i = 2 zeta w J_i (w = 2 pi servo_hz). Since diag(J) dominates M
/// (Gershgorin), every mode of the coupled chain is at least critically damped at no less than
/// `servo_hz`; with damping proportional to stiffness (damping/kp = 2 zeta / w, the servos'
/// lag) the slowest mode decays at about w / (2 zeta). Sizing on M_ii alone, as a decoupled
/// joint would be, leaves the whole-body mode at zeta/sqrt(lambda_max) (0.31 on snake24): it rings.
struct SnakeSpec {
  std::string name = "snake24";          // model name
  int joints = 24;                       // number of hinge joints (= nested bodies)
  int module_joints = 8;                 // joints per module: a boundary site after each module
  std::string pattern = "yaw-pitch";     // yaw-pitch | pitch-yaw | planar | universal | yaw-pitch-roll
  double link_length = 1.5;              // link length (model units)
  double link_radius = 0.12;             // capsule radius
  double link_mass = 1.0;                // mass of one link
  double range_deg = 70.0;               // joint limit, symmetric (degrees)
  double servo_hz = 6.0;                 // servo bandwidth: natural frequency of the coupled bound (Hz)
  double servo_zeta = 1.0;               // servo damping ratio (of the coupled bound)
  double armature = 0.01;                // joint armature (rotor inertia)
  double timestep = 0.002;               // simulation timestep (s), Euler integrator
  /// Joint speed limit (rad/s): the range of each joint's rate feed-forward motor, whose
  /// control is the target's rate (3 rad/s: a typical servo's).
  double speed_limit = 3.0;
  /// Insertion: > 0 puts the chain on a carriage, a body with a slide joint `insertion` along
  /// the chain base's x axis, range [0, insertion], driven by a position actuator `insertion`
  /// sized like the hinges for the mass it carries (carriage and robot) at `insertion_hz`.
  double insertion = 0.0;
  double carriage_mass = 2.0;            // mass of the carriage body
  double insertion_hz = 6.0;             // insertion servo bandwidth (Hz), critically damped
};

/// The repeating joint pattern for a pattern name; throws std::invalid_argument if unknown.
std::vector<JointPattern> PatternFor(const std::string& pattern);

/// The MJCF text of the robot (no floor, no light: see SceneXml). Throws std::invalid_argument
/// for out-of-range parameters.
std::string SnakeXml(const SnakeSpec& spec);

/// The MJCF text of a scene that <include>s `robot_file` and adds floor, lights and cameras.
std::string SceneXml(const SnakeSpec& spec, const std::string& robot_file);

}  // namespace hyperfit
