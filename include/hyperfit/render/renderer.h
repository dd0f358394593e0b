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
  /// In figures (RenderFigure): 0 draws the marker where it is; k > 0 draws it in front of
  /// the scene (moved along its view ray, so it shows at the same place), higher layers in
  /// front of lower ones. Ignored by Render.
  int layer = 0;
};

/// One pane of a figure: an orthographic-looking view (a camera far away along -forward with
/// a narrow field of view, since MuJoCo 2.2.2 has no orthographic camera).
struct FigureView {
  int left = 0, top = 0, width = 0, height = 0;  ///< the pane in pixels, rows top-down
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< world point at the pane's centre
  Eigen::Vector3d forward{0, 0, -1};  ///< viewing direction
  Eigen::Vector3d up{0, 1, 0};        ///< world direction shown upwards (made normal to forward)
  double half_height = 10;  ///< world units from the centre to the pane's top edge
  double depth = 10;        ///< half-depth of the content along forward, world units
  /// Scale of world z about center.z() in this view (> 1 exaggerates small heights). Model
  /// geoms and markers keep their thickness; their positions and lengths are scaled.
  double z_scale = 1;
  std::vector<Marker> markers;  ///< markers of this view only (in addition to the common ones)
};

/// A filled rectangle drawn over a figure, pixels, rows top-down.
struct FigureRect {
  int left = 0, top = 0, width = 0, height = 0;
  std::array<float, 4> rgba{0, 0, 0, 1};
};

/// A line of text drawn over a figure: (x, y) is its top-left corner in pixels, rows top-down.
struct FigureText {
  int x = 0, y = 0;
  std::string text;
  std::array<float, 3> rgb{0, 0, 0};
  bool big = false;  ///< MuJoCo's big font instead of the normal one
};

/// A still made of several views with 2-D annotations (legend, scale bar, titles).
struct Figure {
  std::array<float, 3> background{1, 1, 1};  ///< behind and around the views
  std::vector<FigureView> views;
  /// Colour overrides of the model's geoms by body id (alpha < 0: keep the model's colour);
  /// empty: the model's colours.
  std::vector<std::array<float, 4>> body_rgba;
  std::vector<FigureRect> rects;  ///< drawn after the views, in order
  std::vector<FigureText> texts;  ///< drawn last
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

  /// Renders `fig`: each view of state `d` with the common `markers` and its own, without
  /// shadows, skybox or planes (no floor), on fig.background, then the rectangles and texts.
  /// Returns a width x height image, rows top-down. Throws std::runtime_error for a view
  /// outside the image, a non-positive size or a rendering failure.
  Image RenderFigure(const mjData* d, const Figure& fig, const std::vector<Marker>& markers = {});

  /// Width and height in pixels of `text` in the normal (or big) font, for laying out texts.
  int TextWidth(const std::string& text, bool big = false) const;
  int TextHeight(bool big = false) const;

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
