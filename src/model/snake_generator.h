// Writes MJCF models of serial snake robots: any number of hinge joints, any repeating axis
// pattern. The committed models/snake24.xml is this generator's output (a test checks it).
#pragma once

#include <string>
#include <vector>

namespace hf {

/// One joint of a repeating pattern: its axis in the body frame and the length of the link
/// that follows it (0 puts the next joint at the same point, as in a universal joint).
struct JointPattern {
  char axis = 'z';          // 'x' roll, 'y' pitch, 'z' yaw (body frame; links run along +x)
  double link_scale = 1.0;  // link length as a multiple of SnakeSpec::link_length
};

/// Parameters of a generated snake. Gains make each joint a critically damped second-order
/// system at `servo_hz` for the inertia it carries in the straight pose.
struct SnakeSpec {
  std::string name = "snake24";          // model name
  int joints = 24;                       // number of hinge joints (= nested bodies)
  int module_joints = 8;                 // joints per module: a boundary site after each module
  std::string pattern = "yaw-pitch";     // yaw-pitch | planar | universal | yaw-pitch-roll
  double link_length = 1.5;              // link length (model units)
  double link_radius = 0.12;             // capsule radius
  double link_mass = 1.0;                // mass of one link
  double range_deg = 70.0;               // joint limit, symmetric (degrees)
  double servo_hz = 4.0;                 // servo natural frequency (Hz)
  double servo_zeta = 1.0;               // servo damping ratio
  double armature = 0.01;                // joint armature (rotor inertia)
  double timestep = 0.001;               // simulation timestep (s)
};

/// The repeating joint pattern for a pattern name; throws std::invalid_argument if unknown.
std::vector<JointPattern> PatternFor(const std::string& pattern);

/// The MJCF text of the robot (no floor, no light: see SceneXml).
std::string SnakeXml(const SnakeSpec& spec);

/// The MJCF text of a scene that <include>s `robot_file` and adds floor, lights and cameras.
std::string SceneXml(const SnakeSpec& spec, const std::string& robot_file);

}  // namespace hf
