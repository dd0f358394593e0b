#include "hyperfit/render/gl_context.h"

#include <cstring>
#include <stdexcept>
#include <string>

#include <GL/osmesa.h>

#include "hyperfit/model/mujoco_util.h"

namespace hyperfit {
namespace internal {

// MuJoCo's GL loader (glad, inside libmujoco) resolves GL entry points at the first
// mjr_makeContext: it dlsym()s eglGetProcAddress, then OSMesaGetProcAddress, then
// glXGetProcAddressARB in the global scope (dlopen(NULL)), and otherwise looks for an
// already-loaded libGLX/libGL/libEGL/libOSMesa with dl_iterate_phdr. This library links
// libOSMesa directly (and nothing else GL-related), so OSMesaGetProcAddress is in the global
// scope and no EGL/GLX symbol can be found first (the OSMesa* calls below make libOSMesa a
// DT_NEEDED dependency of every executable that links hyperfit_render, even with --as-needed).

GlContext::GlContext(const mjModel* m, int width, int height, int fontscale, const char* what)
    : width_(width), height_(height) {
  InstallMujocoHandlers();
  const std::string prefix = std::string(what) + ": ";
  if (!m) throw std::runtime_error(prefix + "null model");
  if (width <= 0 || height <= 0) {
    throw std::runtime_error(prefix + "invalid size " + std::to_string(width) + "x" +
                             std::to_string(height));
  }
  if (width > m->vis.global.offwidth || height > m->vis.global.offheight) {
    throw std::runtime_error(prefix + "requested " + std::to_string(width) + "x" +
                             std::to_string(height) + " exceeds the model's offscreen buffer " +
                             std::to_string(m->vis.global.offwidth) + "x" +
                             std::to_string(m->vis.global.offheight) +
                             " (raise <visual><global offwidth=... offheight=.../>)");
  }
  mjr_defaultContext(&con_);
  ctx_ = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 8, nullptr);
  if (!ctx_) throw std::runtime_error(prefix + "OSMesaCreateContextExt failed");
  buffer_.resize(4u * static_cast<size_t>(width) * static_cast<size_t>(height));
  if (!OSMesaMakeCurrent(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, width, height)) {
    Destroy();
    throw std::runtime_error(prefix + "OSMesaMakeCurrent failed");
  }
  try {
    mjr_makeContext(m, &con_, fontscale);
    con_made_ = true;
    mjr_setBuffer(mjFB_OFFSCREEN, &con_);
  } catch (const std::exception& e) {
    Destroy();
    throw std::runtime_error(prefix + "cannot make the MuJoCo render context: " + e.what());
  }
  if (con_.currentBuffer != mjFB_OFFSCREEN || con_.offWidth < width || con_.offHeight < height) {
    Destroy();
    throw std::runtime_error(prefix + "MuJoCo's offscreen buffer is not available");
  }
}

GlContext::~GlContext() { Destroy(); }

void GlContext::Destroy() {
  if (!ctx_) return;
  if (con_made_) {
    // the GL objects belong to this context: free them with it current
    if (OSMesaMakeCurrent(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, width_, height_)) {
      try {
        mjr_freeContext(&con_);
      } catch (...) {  // destructors must not throw
      }
    }
    con_made_ = false;
  }
  if (OSMesaGetCurrentContext() == ctx_) {
    OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);  // unbind: never leave a dangling current context
  }
  OSMesaDestroyContext(ctx_);
  ctx_ = nullptr;
}

void GlContext::MakeCurrent() {
  if (OSMesaGetCurrentContext() != ctx_ &&
      !OSMesaMakeCurrent(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, width_, height_)) {
    throw std::runtime_error("OSMesaMakeCurrent failed");
  }
  mjr_setBuffer(mjFB_OFFSCREEN, &con_);
}

std::vector<unsigned char> GlContext::ReadTopDown() {
  const size_t row = 3u * static_cast<size_t>(width_);
  std::vector<unsigned char> bottom_up(row * static_cast<size_t>(height_));
  mjrRect rect = {0, 0, width_, height_};
  mjr_readPixels(bottom_up.data(), nullptr, rect, &con_);
  std::vector<unsigned char> top_down(bottom_up.size());
  for (int y = 0; y < height_; ++y) {
    std::memcpy(&top_down[static_cast<size_t>(y) * row],
                &bottom_up[static_cast<size_t>(height_ - 1 - y) * row], row);
  }
  return top_down;
}

}  // namespace internal
}  // namespace hyperfit
