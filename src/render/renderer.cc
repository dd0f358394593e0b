#include "hyperfit/render/renderer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

#include "hyperfit/model/mujoco_util.h"
#include "hyperfit/model/pose.h"
#include "hyperfit/render/gl_context.h"

namespace hyperfit {

namespace {

// Appends one geom for `mk` (with position, axes and sizes given separately) to the scene;
// false if the scene is full.
bool AddGeom(mjvScene* scn, int type, const Eigen::Vector3d& p, const Eigen::Matrix3d& R, const Eigen::Vector3d& size,
             const std::array<float, 4>& rgba, float emission = -1) {
  if (scn->ngeom >= scn->maxgeom) return false;
  mjvGeom* g = &scn->geoms[scn->ngeom];
  mjtNum sz[3], pos[3], mat[9];
  for (int i = 0; i < 3; ++i) {
    sz[i] = size[i];
    pos[i] = p[i];
    for (int j = 0; j < 3; ++j) mat[3 * i + j] = R(i, j);  // row-major, as MuJoCo
  }
  mjv_initGeom(g, type, sz, pos, mat, rgba.data());
  g->category = mjCAT_DECOR;
  g->objtype = mjOBJ_UNKNOWN;
  g->objid = -1;
  if (emission >= 0) {
    g->emission = emission;
    g->specular = 0;
  }
  ++scn->ngeom;
  return true;
}


// A geom's placement scaled by k in world z about height zc: its centre moves, its local z
// axis (a capsule's, cylinder's or box's length) stretches with it; thickness is kept.
void ScaleZ(double zc, double k, Eigen::Vector3d* p, Eigen::Matrix3d* R, Eigen::Vector3d* size, int type) {
  p->z() = zc + k * (p->z() - zc);
  if (type == mjGEOM_SPHERE) return;
  Eigen::Vector3d a = R->col(2);
  a.z() *= k;
  const double stretch = a.norm();
  if (stretch < 1e-12) return;
  if (type == mjGEOM_CAPSULE || type == mjGEOM_CYLINDER || type == mjGEOM_BOX || type == mjGEOM_ELLIPSOID)
    (*size)[2] *= stretch;
  *R = FrameWithZ(a, R->col(0));
}

// How a figure view is seen: from a camera far away along -forward with a narrow field of
// view, its near and far planes around the content and the layered markers' slabs in front.
struct ViewCamera {
  Eigen::Vector3d f, up, eye;  // unit viewing direction and up, the camera's position
  double radius = 0;           // of the content's bounding box around the view's centre
  double D = 0;                // the camera's distance from the centre
  double slab = 0;             // the depth of one marker layer
  double near = 0, far = 0;
  double half_height = 0;      // the view's, world units
};

ViewCamera CameraOf(const FigureView& v, const std::vector<Marker>& markers) {
  ViewCamera c;
  c.f = v.forward.normalized();
  c.up = v.up - v.up.dot(c.f) * c.f;
  if (c.up.norm() < 1e-9) c.up = c.f.unitOrthogonal();
  c.up.normalize();
  const double half_width = v.half_height * v.width / v.height;
  c.radius = std::sqrt(half_width * half_width + v.half_height * v.half_height + v.depth * v.depth);
  // far enough that the perspective changes sizes by at most 1 % across the depth
  c.D = 100 * c.radius;
  // layered markers go in front of the content, one slab of depth per layer
  int layers = 0;
  for (const Marker& mk : markers) layers = std::max(layers, mk.layer);
  for (const Marker& mk : v.markers) layers = std::max(layers, mk.layer);
  c.slab = 0.2 * v.depth + 0.02 * c.radius;
  c.near = c.D - v.depth - (layers + 1) * c.slab;
  c.far = c.D + 1.2 * v.depth + c.slab;
  c.eye = v.center - c.D * c.f;
  c.half_height = v.half_height;
  return c;
}

// A scene geom's placement scaled by k in world z about height zc (ScaleZ).
void ScaleGeomZ(double zc, double k, mjvGeom* g) {
  Eigen::Vector3d p(g->pos[0], g->pos[1], g->pos[2]), size(g->size[0], g->size[1], g->size[2]);
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = g->mat[3 * r + c];
  ScaleZ(zc, k, &p, &R, &size, g->type);
  for (int r = 0; r < 3; ++r) {
    g->pos[r] = static_cast<float>(p[r]);
    g->size[r] = static_cast<float>(size[r]);
    for (int c = 0; c < 3; ++c) g->mat[3 * r + c] = static_cast<float>(R(r, c));
  }
}

// Throws unless view v fits a width x height image and its sizes are positive.
void CheckView(const FigureView& v, int width, int height) {
  if (v.width <= 0 || v.height <= 0 || v.left < 0 || v.top < 0 || v.left + v.width > width ||
      v.top + v.height > height)
    throw std::runtime_error("OffscreenRenderer: figure view " + std::to_string(v.width) + "x" +
                             std::to_string(v.height) + "+" + std::to_string(v.left) + "+" + std::to_string(v.top) +
                             " is not inside the " + std::to_string(width) + "x" + std::to_string(height) + " image");
  if (!(v.half_height > 0) || !(v.depth > 0) || !(v.z_scale > 0) || v.forward.norm() < 1e-9)
    throw std::runtime_error("OffscreenRenderer: figure view: half_height, depth, z_scale and forward must be positive");
}

}  // namespace

struct OffscreenRenderer::Impl {
  Impl(const mjModel* model, int width, int height, int max_geoms)
      : m(model), gl(model, width, height, mjFONTSCALE_150, "OffscreenRenderer") {
    mjv_defaultOption(&opt);
    mjv_defaultScene(&scn);
    try {
      mjv_makeScene(m, &scn, max_geoms);
    } catch (const std::exception& e) {
      mjv_freeScene(&scn);
      throw std::runtime_error(std::string("OffscreenRenderer: cannot make the scene: ") + e.what());
    }
  }
  ~Impl() { mjv_freeScene(&scn); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  // The parts of a figure view (OffscreenRenderer::RenderFigure), in the order they are done.
  void UpdateScene(const mjData* d, const FigureView& v, const ViewCamera& c);
  void RestyleModelGeoms(const Figure& fig, const FigureView& v);
  int AddMarkers(const FigureView& v, const ViewCamera& c, const std::vector<Marker>& markers);
  void AddBackdrop(const FigureView& v, const ViewCamera& c, const std::array<float, 3>& bg);
  void RenderView(const mjrRect& viewport, const ViewCamera& c);

  const mjModel* m;
  internal::GlContext gl;
  mjvOption opt;
  mjvScene scn;
};

OffscreenRenderer::OffscreenRenderer(const mjModel* m, int width, int height, int max_geoms)
    : width_(width), height_(height) {
  if (max_geoms < 1) throw std::runtime_error("OffscreenRenderer: max_geoms must be positive");
  impl_ = std::make_unique<Impl>(m, width, height, max_geoms);
}

OffscreenRenderer::~OffscreenRenderer() = default;
OffscreenRenderer::OffscreenRenderer(OffscreenRenderer&&) noexcept = default;
OffscreenRenderer& OffscreenRenderer::operator=(OffscreenRenderer&&) noexcept = default;

namespace {
// the frame just drawn, top row first
Image ReadImage(internal::GlContext* gl, int width, int height) {
  Image img;
  img.width = width;
  img.height = height;
  img.rgb = gl->ReadTopDown();
  return img;
}

// a rectangle given with rows top-down as OpenGL's bottom-up one, in an image this high
mjrRect GlRect(int image_height, int left, int top, int w, int h) { return mjrRect{left, image_height - top - h, w, h}; }

// A figure's rectangles, then its texts, over what r has drawn.
void DrawOverlays(const OffscreenRenderer& r, mjrContext* con, const Figure& fig) {
  for (const FigureRect& rc : fig.rects) {
    if (rc.width <= 0 || rc.height <= 0) continue;
    mjr_rectangle(GlRect(r.height(), rc.left, rc.top, rc.width, rc.height), rc.rgba[0], rc.rgba[1], rc.rgba[2],
                  rc.rgba[3]);
  }
  for (const FigureText& t : fig.texts) {
    if (t.text.empty()) continue;
    const int w = std::max(1, r.TextWidth(t.text, t.big)), h = std::max(1, r.TextHeight(t.big));
    // mjr_text places text relative to the current viewport, which mjr_rectangle sets
    mjr_rectangle(GlRect(r.height(), t.x, t.y, w, h), 0, 0, 0, 0);
    mjr_text(t.big ? mjFONT_BIG : mjFONT_NORMAL, t.text.c_str(), con, 0, 0.25f, t.rgb[0], t.rgb[1], t.rgb[2]);
  }
}
}  // namespace

Image OffscreenRenderer::Render(const mjData* d, const CameraSpec& cam_spec,
                                const std::vector<Marker>& markers,
                                const std::string& overlay_text) {
  if (!impl_) throw std::runtime_error("OffscreenRenderer: used after move");
  if (!d) throw std::runtime_error("OffscreenRenderer: null mjData");
  Impl& s = *impl_;
  const mjModel* m = s.m;

  mjvCamera cam;
  mjv_defaultCamera(&cam);
  if (!cam_spec.name.empty()) {
    const int id = mj_name2id(m, mjOBJ_CAMERA, cam_spec.name.c_str());
    if (id < 0) throw std::runtime_error("OffscreenRenderer: no camera named '" + cam_spec.name + "'");
    cam.type = mjCAMERA_FIXED;
    cam.fixedcamid = id;
  } else {
    cam.type = mjCAMERA_FREE;
    for (int i = 0; i < 3; ++i) cam.lookat[i] = cam_spec.lookat[i];
    cam.distance = cam_spec.distance;
    cam.azimuth = cam_spec.azimuth;
    cam.elevation = cam_spec.elevation;
  }

  s.gl.MakeCurrent();
  try {
    // mjv_updateScene does not change the simulation state (see the header)
    mjv_updateScene(m, const_cast<mjData*>(d), &s.opt, nullptr, &cam, mjCAT_ALL, &s.scn);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("OffscreenRenderer: ") + e.what());
  }

  dropped_markers_ = 0;
  for (const Marker& mk : markers)
    if (!AddGeom(&s.scn, mk.type, mk.pos, mk.R, mk.size, mk.rgba)) ++dropped_markers_;

  const mjrRect viewport = {0, 0, width_, height_};
  try {
    mjr_render(viewport, &s.scn, s.gl.con());
    if (!overlay_text.empty()) {
      mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, overlay_text.c_str(), nullptr,
                  s.gl.con());
    }
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("OffscreenRenderer: ") + e.what());
  }
  return ReadImage(&s.gl, width_, height_);
}

int OffscreenRenderer::TextWidth(const std::string& text, bool big) const {
  if (!impl_) return 0;
  const mjrContext* con = impl_->gl.con();
  int w = 0;
  for (unsigned char c : text) w += big ? con->charWidthBig[c] : con->charWidth[c];
  return w;
}

int OffscreenRenderer::TextHeight(bool big) const {
  if (!impl_) return 0;
  return big ? impl_->gl.con()->charHeightBig : impl_->gl.con()->charHeight;
}

void OffscreenRenderer::Impl::UpdateScene(const mjData* d, const FigureView& v, const ViewCamera& c) {
  mjvCamera cam;  // the headlight follows this camera
  mjv_defaultCamera(&cam);
  cam.type = mjCAMERA_FREE;
  for (int i = 0; i < 3; ++i) cam.lookat[i] = v.center[i];
  cam.distance = c.D;
  cam.azimuth = std::atan2(c.f.y(), c.f.x()) * 180 / mjPI;
  cam.elevation = std::asin(std::max(-1.0, std::min(1.0, c.f.z()))) * 180 / mjPI;
  mjv_updateScene(m, const_cast<mjData*>(d), &opt, nullptr, &cam, mjCAT_ALL, &scn);
}

void OffscreenRenderer::Impl::RestyleModelGeoms(const Figure& fig, const FigureView& v) {
  // no floor: drop planes; colour overrides and the height scale on the model's geoms
  int n = 0;
  for (int i = 0; i < scn.ngeom; ++i) {
    mjvGeom g = scn.geoms[i];
    if (g.type == mjGEOM_PLANE) continue;
    if (g.objtype == mjOBJ_GEOM && g.objid >= 0 && g.objid < m->ngeom) {
      const int b = m->geom_bodyid[g.objid];
      if (b >= 0 && b < static_cast<int>(fig.body_rgba.size()) && fig.body_rgba[b][3] >= 0)
        for (int k = 0; k < 4; ++k) g.rgba[k] = fig.body_rgba[b][k];
    }
    if (v.z_scale != 1) ScaleGeomZ(v.center.z(), v.z_scale, &g);
    scn.geoms[n++] = g;
  }
  scn.ngeom = n;
}

int OffscreenRenderer::Impl::AddMarkers(const FigureView& v, const ViewCamera& c, const std::vector<Marker>& markers) {
  int dropped = 0;
  for (const Marker& mk : markers) {
    Eigen::Vector3d p = mk.pos, size = mk.size;
    Eigen::Matrix3d R = mk.R;
    if (v.z_scale != 1) ScaleZ(v.center.z(), v.z_scale, &p, &R, &size, mk.type);
    if (mk.layer > 0) {
      // along the ray from the eye to the near side of the content, in its layer's slab
      const double dist = (p - c.eye).dot(c.f);
      const double target = c.D - v.depth - mk.layer * c.slab;
      if (dist > 1e-9) p = c.eye + (p - c.eye) * (target / dist);
    }
    if (!AddGeom(&scn, mk.type, p, R, size, mk.rgba)) ++dropped;
  }
  return dropped;
}

void OffscreenRenderer::Impl::AddBackdrop(const FigureView& v, const ViewCamera& c, const std::array<float, 3>& bg) {
  // a flat, self-lit sheet behind the content
  const std::array<float, 4> sheet{bg[0], bg[1], bg[2], 1};
  AddGeom(&scn, mjGEOM_BOX, v.center + (1.1 * v.depth) * c.f, FrameWithZ(c.f, c.up),
          Eigen::Vector3d(4 * c.radius, 4 * c.radius, 0.01 * v.depth), sheet, 1);
}

void OffscreenRenderer::Impl::RenderView(const mjrRect& viewport, const ViewCamera& c) {
  for (int k = 0; k < 2; ++k) {
    mjvGLCamera& gc = scn.camera[k];
    for (int i = 0; i < 3; ++i) {
      gc.pos[i] = static_cast<float>(c.eye[i]);
      gc.forward[i] = static_cast<float>(c.f[i]);
      gc.up[i] = static_cast<float>(c.up[i]);
    }
    gc.frustum_center = 0;
    gc.frustum_near = static_cast<float>(c.near);
    gc.frustum_far = static_cast<float>(c.far);
    gc.frustum_top = static_cast<float>(c.half_height * c.near / c.D);
    gc.frustum_bottom = -gc.frustum_top;
  }
  // no shadows, skybox or reflections in a figure
  const mjtByte shadow = scn.flags[mjRND_SHADOW], sky = scn.flags[mjRND_SKYBOX],
                reflection = scn.flags[mjRND_REFLECTION];
  scn.flags[mjRND_SHADOW] = 0;
  scn.flags[mjRND_SKYBOX] = 0;
  scn.flags[mjRND_REFLECTION] = 0;
  mjr_render(viewport, &scn, gl.con());
  scn.flags[mjRND_SHADOW] = shadow;
  scn.flags[mjRND_SKYBOX] = sky;
  scn.flags[mjRND_REFLECTION] = reflection;
}

Image OffscreenRenderer::RenderFigure(const mjData* d, const Figure& fig, const std::vector<Marker>& markers) {
  if (!impl_) throw std::runtime_error("OffscreenRenderer: used after move");
  if (!d) throw std::runtime_error("OffscreenRenderer: null mjData");
  Impl& s = *impl_;
  for (const FigureView& v : fig.views) CheckView(v, width_, height_);
  s.gl.MakeCurrent();
  dropped_markers_ = 0;
  try {
    const std::array<float, 3>& bg = fig.background;
    mjr_rectangle(mjrRect{0, 0, width_, height_}, bg[0], bg[1], bg[2], 1);
    for (const FigureView& v : fig.views) {
      const ViewCamera c = CameraOf(v, markers);
      s.UpdateScene(d, v, c);
      s.RestyleModelGeoms(fig, v);
      dropped_markers_ += s.AddMarkers(v, c, markers);
      dropped_markers_ += s.AddMarkers(v, c, v.markers);
      s.AddBackdrop(v, c, bg);
      s.RenderView(GlRect(height_, v.left, v.top, v.width, v.height), c);
    }
    DrawOverlays(*this, s.gl.con(), fig);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("OffscreenRenderer: ") + e.what());
  }
  return ReadImage(&s.gl, width_, height_);
}

}  // namespace hyperfit
