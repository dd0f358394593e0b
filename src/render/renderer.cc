#include "hyperfit/render/renderer.h"

#include <stdexcept>

#include "hyperfit/model/mujoco_util.h"
#include "hyperfit/render/gl_context.h"

namespace hyperfit {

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
  for (const Marker& mk : markers) {
    if (s.scn.ngeom >= s.scn.maxgeom) {
      ++dropped_markers_;
      continue;
    }
    mjvGeom* g = &s.scn.geoms[s.scn.ngeom];
    mjtNum size[3], pos[3], mat[9];
    for (int i = 0; i < 3; ++i) {
      size[i] = mk.size[i];
      pos[i] = mk.pos[i];
      for (int j = 0; j < 3; ++j) mat[3 * i + j] = mk.R(i, j);  // row-major, as MuJoCo
    }
    mjv_initGeom(g, mk.type, size, pos, mat, mk.rgba.data());
    g->category = mjCAT_DECOR;
    g->objtype = mjOBJ_UNKNOWN;
    g->objid = -1;
    ++s.scn.ngeom;
  }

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
  Image img;
  img.width = width_;
  img.height = height_;
  img.rgb = s.gl.ReadTopDown();
  return img;
}

}  // namespace hyperfit
