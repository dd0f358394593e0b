// A rigid transform (rotation + translation), the one pose type of hyperfit.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace hyperfit {

/// X_AB: the pose of frame B in frame A. `R` maps B coordinates to A, `p` is B's origin in A.
struct Pose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();

  /// X_AC = X_AB * X_BC.
  Pose operator*(const Pose& X_BC) const { return Pose{R * X_BC.R, p + R * X_BC.p}; }
  /// X_BA.
  Pose Inverse() const { return Pose{R.transpose(), -(R.transpose() * p)}; }
  /// A point given in B, expressed in A.
  Eigen::Vector3d operator*(const Eigen::Vector3d& p_B) const { return p + R * p_B; }

  static Pose Translation(const Eigen::Vector3d& t) { return Pose{Eigen::Matrix3d::Identity(), t}; }
  /// From a MuJoCo position and (w, x, y, z) quaternion.
  static Pose FromPosQuat(const double* pos, const double* quat) {
    Eigen::Quaterniond q(quat[0], quat[1], quat[2], quat[3]);
    return Pose{q.normalized().toRotationMatrix(), Eigen::Vector3d(pos[0], pos[1], pos[2])};
  }
};

/// Rotation by `angle` (rad) about the unit axis `u` (Rodrigues).
inline Eigen::Matrix3d AxisRotation(const Eigen::Vector3d& u, double angle) {
  const double s = std::sin(angle), c = std::cos(angle), t = 1.0 - c;
  Eigen::Matrix3d R;
  R << c + t * u.x() * u.x(), t * u.x() * u.y() - s * u.z(), t * u.x() * u.z() + s * u.y(),
      t * u.x() * u.y() + s * u.z(), c + t * u.y() * u.y(), t * u.y() * u.z() - s * u.x(),
      t * u.x() * u.z() - s * u.y(), t * u.y() * u.z() + s * u.x(), c + t * u.z() * u.z();
  return R;
}

/// Orientation error of `R` with respect to the desired `R_d` (both in one frame), from unit
/// quaternions: e = 2 * sign(w) * vec(q_d * q^-1), i.e. the rotation vector that turns R
/// into R_d for small errors, with no representation singularity (Siciliano, ch. 3.7.3).
inline Eigen::Vector3d OrientationError(const Eigen::Matrix3d& R_d, const Eigen::Matrix3d& R) {
  Eigen::Quaterniond qe(R_d * R.transpose());
  const double sign = qe.w() < 0 ? -1.0 : 1.0;
  return 2.0 * sign * qe.vec();
}

/// The angle (rad) of the rotation between R_a and R_b.
inline double RotationAngle(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  Eigen::AngleAxisd aa(R_a.transpose() * R_b);
  return std::abs(aa.angle());
}

/// The minimal rotation taking unit vector a onto unit vector b (for b = -a, a half turn
/// about an axis perpendicular to a).
inline Eigen::Matrix3d MinimalRotation(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return Eigen::Quaterniond::FromTwoVectors(a, b).toRotationMatrix();
}

/// A rotation whose z axis is z_in's direction and whose x axis is x_hint's part across it
/// (any perpendicular when x_hint is, within 1e-6, along z_in): a marker's or a link's frame.
inline Eigen::Matrix3d FrameWithZ(const Eigen::Vector3d& z_in, const Eigen::Vector3d& x_hint) {
  const Eigen::Vector3d z = z_in.normalized();
  Eigen::Vector3d x = x_hint - x_hint.dot(z) * z;
  if (x.norm() < 1e-6) x = z.unitOrthogonal();
  x.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

}  // namespace hyperfit
