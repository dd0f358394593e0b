// A serial chain of hinge joints read from a MuJoCo model, and its kinematics.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

#include "hyperfit/model/pose.h"

namespace hyperfit {

/// Most joints a module may have: module Jacobians are fixed-capacity (no heap).
constexpr int kMaxModuleJoints = 32;
using ModuleJacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxModuleJoints>;
using ModuleVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxModuleJoints, 1>;

/// The constant description of a serial hinge chain (cf. mjModel, pinocchio::Model).
///
/// Frames: E_{-1} is the chain base; joint i turns about axis u_i (unit, in E_{i-1}) through
/// the origin of E_{i-1}; E_i = E_{i-1} * Rot(u_i, q_i) * L_i is the "end frame" of link i,
/// which is the base frame of joint i+1 (its origin the next joint's anchor) or, for the last
/// link, the `tip` site. Links of the generated snakes run along their end frame's +x axis.
/// A sub-chain (a module) is a Chain of its own whose base is the full chain's E_{first-1}.
class Chain {
 public:
  /// Reads the chain from a compiled model. `source` (a file name) prefixes every error.
  /// Throws std::runtime_error if the joints are not a serial chain of limited hinges ending
  /// in a site named `tip`, optionally on one insertion carriage: a body with a single limited
  /// slide joint, a jointless-path ancestor of the first hinge's body (and itself under the
  /// world through jointless bodies only). Any other joint is rejected.
  ///
  /// The chain is the hinges only: joints(), root_body() and every hinge's data are the same
  /// with or without a carriage. The insertion joint is described apart (insertion_joint()...).
  /// model_base() is the root body's world pose at insertion 0; at insertion s the whole chain,
  /// base included, is translated by s along the slide axis: see BaseAtInsertion.
  static Chain FromModel(const mjModel* m, const std::string& source);

  /// A sub-chain (identity root offset, no MuJoCo ids or names) from its joints' axes, links
  /// and limits, as Sub() makes them: how a module's chain is rebuilt from bytes. Throws
  /// std::invalid_argument on mismatched sizes, a non-unit axis or an empty or inverted range.
  static Chain FromParts(std::vector<Eigen::Vector3d> axes, std::vector<Pose> links, std::vector<double> lower,
                         std::vector<double> upper);

  /// The joints [first, first + count) as a chain of their own, based at E_{first-1}.
  Chain Sub(int first, int count) const;

  /// The joints of `a` followed by those of `b`, b's base E_{-1} placed at a's last end frame
  /// (its tip), a's root offset kept. For robots too long for one MJCF (MuJoCo 2.2.2's XML
  /// parser rejects nesting deeper than 100 elements); MuJoCo ids are -1, as in sub-chains.
  static Chain Concat(const Chain& a, const Chain& b);

  int joints() const { return static_cast<int>(axis_.size()); }
  const Eigen::Vector3d& axis(int i) const { return axis_[i]; }
  const Pose& link(int i) const { return link_[i]; }
  /// From the chain root body frame to E_{-1} (identity for sub-chains and our snakes).
  const Pose& root_offset() const { return root_offset_; }
  double lower(int i) const { return lower_[i]; }
  double upper(int i) const { return upper_[i]; }
  /// Length of link i: |L_i.p|, the distance between consecutive joint anchors.
  double link_length(int i) const { return link_[i].p.norm(); }
  double length() const;  // sum of link lengths
  /// The joints whose links a curve of arc length `arc` covers from the base (a link counts
  /// once the curve reaches half-way along it): a partial fit fits these, the rest stay straight.
  int JointsCovering(double arc) const;

  /// MuJoCo ids (full chains only; -1 in sub-chains).
  int root_body() const { return root_body_; }
  int tip_site() const { return tip_site_; }
  int qpos_adr(int i) const { return qpos_adr_[i]; }
  int dof_adr(int i) const { return dof_adr_[i]; }
  int body(int i) const { return body_[i]; }
  const std::string& joint_name(int i) const { return name_[i]; }
  /// Anchor of joint i in its body frame (MuJoCo's jnt_pos), for body-frame comparisons.
  const Eigen::Vector3d& anchor(int i) const { return anchor_[i]; }
  /// World pose of the root body as the model file places it (at insertion 0 if there is a
  /// carriage).
  const Pose& model_base() const { return model_base_; }

  /// The insertion (slide) joint carrying the chain, if the model has one (full chains only).
  /// MuJoCo joint id, -1 if none; its qpos and dof addresses (-1 if none).
  int insertion_joint() const { return insertion_joint_; }
  int insertion_qpos_adr() const { return insertion_qpos_adr_; }
  int insertion_dof_adr() const { return insertion_dof_adr_; }
  /// The carriage: the body holding the slide joint (-1 if none).
  int insertion_body() const { return insertion_body_; }
  /// Unit slide axis in the carriage's body frame (zero if none).
  const Eigen::Vector3d& insertion_axis() const { return insertion_axis_; }
  /// World pose of the carriage at insertion 0 (identity if none); the slide axis in the world
  /// is insertion_frame().R * insertion_axis().
  const Pose& insertion_frame() const { return insertion_frame_; }
  /// Insertion limits (the slide joint's range; 0, 0 if none).
  double insertion_lower() const { return insertion_lower_; }
  double insertion_upper() const { return insertion_upper_; }
  /// The chain's base X_WB at insertion s, given X_WB0 its base at insertion 0 (e.g. the
  /// solver's base): X_WB0 translated by s along the slide axis in the world. X_WB0 itself
  /// without a carriage.
  Pose BaseAtInsertion(const Pose& X_WB0, double s) const;

 private:
  std::vector<Eigen::Vector3d> axis_, anchor_;
  std::vector<Pose> link_;
  std::vector<double> lower_, upper_;
  std::vector<int> qpos_adr_, dof_adr_, body_;
  std::vector<std::string> name_;
  Pose root_offset_, model_base_;
  int root_body_ = -1, tip_site_ = -1;
  // the insertion carriage (full chains read from a model only)
  int insertion_joint_ = -1, insertion_qpos_adr_ = -1, insertion_dof_adr_ = -1, insertion_body_ = -1;
  Eigen::Vector3d insertion_axis_ = Eigen::Vector3d::Zero();
  Pose insertion_frame_;
  double insertion_lower_ = 0, insertion_upper_ = 0;
};

/// Workspace for Chain kinematics, allocated once (cf. mjData, pinocchio::Data).
struct ChainData {
  explicit ChainData(const Chain& chain) : frames(chain.joints() + 1) {}
  /// frames[0] = E_{-1} (chain base), frames[i+1] = E_i, in the caller's reference frame.
  std::vector<Pose> frames;
};

/// Forward kinematics: every end frame, given the pose X_RB of the chain's root body in the
/// reference frame R (world for a full chain; identity for a module in its own base frame).
void ForwardKinematics(const Chain& chain, const Pose& X_RB, const double* q, ChainData* data);
/// Frames first + 1 .. last from frame `first` (already in `data`), as ForwardKinematics computes
/// them, bit for bit: a chain solved joint range after joint range extends its frames.
void ForwardKinematicsFrom(const Chain& chain, const double* q, int first, int last, ChainData* data);

/// Geometric Jacobian (6 x joints, [linear; angular], reference frame of the last
/// ForwardKinematics) of end frame E_c, c in [0, joints); columns of joints beyond c are 0.
void FrameJacobian(const Chain& chain, const ChainData& data, int c, Eigen::Ref<Eigen::MatrixXd> J);

/// Position Jacobian (3 x joints) of the origin of E_c, same conventions.
void PointJacobian(const Chain& chain, const ChainData& data, int c, Eigen::Ref<Eigen::MatrixXd> J);

}  // namespace hyperfit
