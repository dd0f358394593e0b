// Offscreen (OSMesa, software) rendering of a MuJoCo model to RGB images.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

#include "hyperfit/render/image.h"

namespace hyperfit {

namespace internal {
class GlContext;
}

/// An extra geom drawn into the scene (not part of the model), e.g. a target point.
struct Marker {
  int type = mjGEOM_SPHERE;  ///< mjtGeom: mjGEOM_SPHERE, mjGEOM_BOX, mjGEOM_CAPSULE, ...
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();            ///< centre, world frame
  Eigen::Vector3d size = Eigen::Vector3d::Constant(0.1);    ///< as mjvGeom::size
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();          ///< orientation, world frame
  std::array<float, 4> rgba{1, 0, 0, 1};                    ///< colour and alpha
};

/// A free camera, or a named camera of the model when `name` is set.
struct CameraSpec {
  std::string name;  ///< model camera name; empty: the free camera given below
  Eigen::Vector3d lookat = Eigen::Vector3d::Zero();  ///< free camera: point looked at
  double distance = 30;   ///< free camera: distance from lookat
  double azimuth = 90;    ///< free camera: degrees, as mjvCamera::azimuth
  double elevation = -45; ///< free camera: degrees, as mjvCamera::elevation (0: horizontal)
};

/// Renders one model offscreen: owns an OSMesa context, a mjrContext and a mjvScene.
/// Several renderers (and plots) may coexist in one process; each call makes its own
/// context current. Not thread-safe; movable, not copyable. The model must outlive it.
class OffscreenRenderer {
 public:
  /// Prepares rendering of `m` at width x height pixels. `max_geoms` is the scene capacity
  /// (model geoms, decorations and markers). Throws std::runtime_error with a clear message
  /// if the size is not positive or exceeds the model's offscreen buffer
  /// (<visual><global offwidth/offheight>), or if OSMesa or MuJoCo's renderer fails.
  OffscreenRenderer(const mjModel* m, int width, int height, int max_geoms = 2000);
  ~OffscreenRenderer();
  OffscreenRenderer(OffscreenRenderer&&) noexcept;
  OffscreenRenderer& operator=(OffscreenRenderer&&) noexcept;
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  /// Renders state `d` (positions as of the last mj_forward/mj_kinematics) seen from `cam`,
  /// with `markers` added to the scene, and `overlay_text` (if not empty) in the top-left
  /// corner. Returns a width x height image, rows top-down. Markers that do not fit in the
  /// scene are dropped (see dropped_markers()). Throws std::runtime_error for an unknown
  /// camera name or a rendering failure.
  /// MuJoCo's mjv_updateScene takes a non-const mjData; the state is not changed (MuJoCo 3
  /// may use d's scratch stack), so do not render one mjData from two threads at once.
  Image Render(const mjData* d, const CameraSpec& cam, const std::vector<Marker>& markers = {},
               const std::string& overlay_text = "");

  /// Number of markers the last Render call had to drop because the scene was full.
  int dropped_markers() const { return dropped_markers_; }
  int width() const { return width_; }    ///< image width in pixels
  int height() const { return height_; }  ///< image height in pixels

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int width_ = 0, height_ = 0;
  int dropped_markers_ = 0;
};

}  // namespace hyperfit
